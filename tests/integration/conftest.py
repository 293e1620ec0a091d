import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for package in ("caves_control", "caves_sim", "caves_analysis"):
    sys.path.insert(0, str(ROOT / "src" / package / "src"))
sys.path.insert(0, str(ROOT / "tests" / "unit"))   # bag_factory: bags written with rosbags
