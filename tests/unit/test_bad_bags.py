"""./caves analyze on files that are not whole bags: one line naming the file, exit 1, no
traceback (issue: zero-byte, truncated, text and PNG files)."""
import numpy as np
import pytest

from caves_analysis.cli import main

from bag_factory import write_run


def good_bag(path):
    t = np.arange(0.0, 3.0, 0.1)
    xy = np.zeros((len(t), 2))
    ones = np.ones(len(t), dtype=bool)
    return write_run(path, t, xy, xy, ones, ones, np.zeros(len(t)), np.zeros(len(t)))


@pytest.mark.parametrize("robots", [False, True])
@pytest.mark.parametrize("kind", ["empty", "truncated", "text", "png"])
def test_a_damaged_or_foreign_file_is_one_line_naming_it(tmp_path, capsys, kind, robots):
    bag = tmp_path / ("%s.bag" % kind)
    if kind == "empty":
        bag.write_bytes(b"")
    elif kind == "truncated":
        bag.write_bytes(good_bag(tmp_path / "good.bag").read_bytes()[:3000])
    elif kind == "text":
        bag.write_text("not a bag\n")
    else:
        bag.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    status = main((["--robots"] if robots else []) + [str(bag), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 1
    assert err.count("\n") == 1 and str(bag) in err and "Traceback" not in err
    assert err.startswith("caves analyze: cannot read %s as a ROS 1 bag: " % bag)
