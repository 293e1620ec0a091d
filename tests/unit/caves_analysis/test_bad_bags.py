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


def test_duplicated_or_backward_stamps_are_refused_naming_the_topic(tmp_path, capsys):
    """1,320 samples for 1,200 frames and S's stamps going back 0.5 s used to be reported as
    "every topic complete (no gaps)", exit 0, with the PnP error doubled."""
    t = np.round(np.arange(0.0, 40.0, 1.0 / 30.0), 6)
    xy = np.zeros((len(t), 2))
    ones, zeros = np.ones(len(t), dtype=bool), np.zeros(len(t))
    back = t.copy()
    back[600:] -= 0.5                                   # S's clock back 0.5 s at 20 s
    every_tenth = np.arange(len(t)) % 10 == 0
    cases = {"back": dict(restamp={"/mallard/tether_state": back}),
             "twice": dict(repeat={"/bluerov/tether_state": every_tenth})}
    for name, edit in cases.items():
        bag = write_run(tmp_path / ("%s.bag" % name), t, xy, xy, ones, ones, zeros, zeros,
                        **edit)
        status = main([str(bag), "--out", str(tmp_path / "out")])
        err = capsys.readouterr().err
        assert status == 1 and err.count("\n") == 1 and "Traceback" not in err, err
        topic = "/mallard/tether_state" if name == "back" else "/bluerov/tether_state"
        assert "stamps out of order" in err and topic in err, err
        assert not (tmp_path / "out" / name / "metrics.json").exists()
    described = order_of(back)
    assert "going back in time, the first at t = 19.500 s" in described
    stamps = np.concatenate([t[:100], t[99:100], t[100:]])    # one message recorded twice
    assert "1 duplicated and 0 going back" in order_of(stamps)
    good = main([str(good_bag(tmp_path / "good.bag")), "--out", str(tmp_path / "out")])
    assert good == 0


def order_of(stamps):
    from caves_analysis.pairing import coverage
    return coverage("s", stamps).describe()


def test_a_robot_bag_whose_stamps_go_back_is_refused_too(tmp_path, capsys):
    """--robots: pairing by nearest stamp across a clock gone back would pair the wrong images."""
    t = np.round(np.arange(0.0, 20.0, 1.0 / 30.0), 6)
    xy = np.zeros((len(t), 2))
    ones, zeros = np.ones(len(t), dtype=bool), np.zeros(len(t))
    back = t.copy()
    back[300:] -= 2.0
    bag = write_run(tmp_path / "s.bag", t, xy, xy, ones, ones, zeros, zeros,
                    restamp={"/mallard/tether_state": back})
    status = main(["--robots", str(bag), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1, err
    assert "stamps going back in time" in err and "/mallard/tether_state" in err
