import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for package in ("caves_common", "caves_control", "caves_sim", "caves_analysis",
                "caves_experiments"):
    sys.path.insert(0, str(ROOT / "src" / package / "src"))
sys.path.insert(0, str(ROOT / "tests" / "unit"))   # bag_factory: bags written with rosbags


def busy_processes(count: int = 0):
    """Processes that each hold a core busy (default: one per core), at normal priority: a
    machine as loaded as CI's may be. Stop them with stop_busy."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"])
            for _ in range(count or os.cpu_count() or 2)]


def stop_busy(processes) -> None:
    for p in processes:
        p.kill()
    for p in processes:
        p.wait()
