"""The launcher's lost-node notice pipe (:mod:`mgt_twin.ros.notice`), without ROS."""
from __future__ import annotations

import os
import subprocess
import sys

from mgt_twin.ros import notice


def test_notice_line_round_trip():
    assert notice.decode(notice.encode(7, ("irb", "sensors")).decode()) == (7, ("irb", "sensors"))
    assert notice.decode(notice.encode(8, ()).decode()) == (8, ())


def test_reader_returns_the_newest_complete_line_and_keeps_a_partial_one():
    r, w = notice.pipe()
    rd = notice.Reader(r)
    assert rd.poll() is None                                   # nothing written: no wait, no notice
    assert w.send(1, ["irb"]) and w.send(2, ["irb", "fuel_controller"])
    assert rd.poll() == (2, ("irb", "fuel_controller"))        # the full set, newest wins
    os.write(w.fd, b"3 sen")                                   # half a line: not a notice yet
    assert rd.poll() is None
    os.write(w.fd, b"sors\n")
    assert rd.poll() == (3, ("sensors",))
    os.write(w.fd, b"garbage\n4 \n")                           # a line that is not ours is skipped
    assert rd.poll() == (4, ())
    w.close()
    assert rd.poll() is None and rd.fd == -1                   # launcher gone: the reader closes
    assert not w.send(5, ["irb"])                              # a closed writer writes nothing


def test_writer_never_blocks_on_a_plant_that_does_not_read_or_is_gone():
    r, w = notice.pipe()
    sent = sum(w.send(i, ["irb", "fuel_controller", "sensors"]) for i in range(20000))
    assert 0 < sent < 20000                                    # the pipe filled; send returned False
    os.close(r)
    assert w.send(1, ["irb"]) is False                         # reader closed: no BrokenPipeError
    w.close()


def test_from_env_finds_the_inherited_read_end_in_a_child():
    r, w = notice.pipe()
    code = ("from mgt_twin.ros import notice\nimport time\nrd = notice.Reader.from_env()\n"
            "got = None\nend = time.monotonic() + 30\n"
            "while got is None and time.monotonic() < end:\n    got = rd.poll(); time.sleep(0.01)\nprint(got)\n")
    p = subprocess.Popen([sys.executable, "-c", code], env={**os.environ, notice.ENV: str(r)}, pass_fds=(r,),
                         stdout=subprocess.PIPE, text=True)
    os.close(r)
    assert w.send(3, ["irb"])
    out, _ = p.communicate(timeout=60)
    w.close()
    assert out.strip() == "(3, ('irb',))"
    assert notice.Reader.from_env({}) is None
    assert notice.Reader.from_env({notice.ENV: "not-a-number"}) is None
    rr, ww = os.pipe()
    os.close(rr)
    os.close(ww)
    assert notice.Reader.from_env({notice.ENV: str(rr)}) is None   # not open here: no reader
