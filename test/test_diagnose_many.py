"""``mgt-twin diagnose-many``: a fleet's runs, one JSON line per bag, in the order given.

Each line is what ``diagnose BAG`` finds (its summary); two Dask workers give the lines of
one process; a bag that cannot be read gets an error line and the others still come, exit
code 2; a bag that does not exist is refused before any work.
"""
from __future__ import annotations

import json

from conftest import ROOT, assert_cli_refused, run_cli, untimed

EFFECTS = ("--effects", "turbine_compressor_heat,combustor_inefficiency")
BAGS = (str(ROOT / "bags" / "hot_start_heat"), str(ROOT / "bags" / "hot_start_clean"))


def _lines(stdout: str) -> list[dict]:
    return [json.loads(ln) for ln in stdout.splitlines() if ln.strip()]


def test_one_line_per_bag_in_order_on_two_workers_as_in_one_process(tmp_path):
    one = run_cli("diagnose-many", *BAGS, *EFFECTS, "--out", str(tmp_path / "one.jsonl"), timeout=600)
    assert one.returncode == 0, one.stderr[-3000:]
    rows = _lines(one.stdout)
    assert [r["bag"] for r in rows] == list(BAGS)
    assert _lines((tmp_path / "one.jsonl").read_text()) == rows
    heat, clean = rows
    # the heat bag hides the compressor-heat effect; the clean bag is the healthy twin's own run
    assert heat["verdict"] != "none" and any(s.startswith("turbine_compressor_heat") for s in heat["chosen"]), heat
    assert clean["verdict"] == "none" and clean["chosen"] == [], clean
    assert heat["J_chosen"] < heat["J_baseline"] and heat["signals_scored"] == 13
    two = run_cli("diagnose-many", *BAGS, *EFFECTS, "--workers", "2", timeout=600)
    assert two.returncode == 0, two.stderr[-3000:]
    assert untimed(_lines(two.stdout)) == untimed(rows)


def test_an_unreadable_bag_gets_its_line_and_the_others_go_on(tmp_path):
    bad = tmp_path / "not_a_bag.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"garbage" * 10)
    r = run_cli("diagnose-many", str(bad), BAGS[1], *EFFECTS, timeout=600)
    assert r.returncode == 2, r.stderr[-3000:]
    first, second = _lines(r.stdout)
    assert first["bag"] == str(bad) and "error" in first and "\n" not in first["error"], first
    assert str(bad) in first["error"]
    assert second["bag"] == BAGS[1] and second["verdict"] == "none", second
    assert "Traceback" not in r.stderr


def test_a_missing_bag_is_refused_before_any_work(tmp_path):
    r = run_cli("diagnose-many", BAGS[1], str(tmp_path / "gone"), str(tmp_path / "gone2"), timeout=120)
    assert_cli_refused(r.returncode, r.stderr, r.stdout, "gone", "BAG", "2 of 3 bags")
    assert r.stdout == ""
