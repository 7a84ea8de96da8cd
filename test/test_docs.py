"""The docs are a reference that cannot drift: README and docs/ show only generated figures.

* every generated block (``<!-- figures:NAME begin -->`` ... ``end -->``) equals what
  ``tools/doc_figures.py`` renders from ``bags/figures.json`` and the shipped configs, and
  ``bags/figures.json`` is what the shipped bags and config give;
* the machine blocks (``bench``, ``bench-diagnosis``) name the commit, the CPU, the cores
  and the load they were measured with, or say how to make them;
* README.md is a short reference (at most 12,000 characters, ``make demo`` and ``make test``);
* every relative link of the pages points to a file (and a heading) that exists;
* no line of the code, the tests, the tools or the docs narrates the history (that is
  ``git log`` and CHANGELOG.md), and no raw benchmark result sits in docs/.
"""
from __future__ import annotations

import hashlib
import importlib.util
import json
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README_MAX = 12_000
HISTORY = r"session [0-9]|issue #?[0-9]+|\bbranch (core|calib|diag)"
PAGES = ("model", "calibration", "diagnosis", "effects", "validation", "ros", "nodes", "replay", "benchmarks")


def _tool():
    spec = importlib.util.spec_from_file_location("doc_figures", ROOT / "tools" / "doc_figures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def tool():
    return _tool()


@pytest.fixture(scope="module")
def rendered(tool):
    return tool.render_all()


def test_readme_is_a_short_reference():
    text = (ROOT / "README.md").read_text()
    assert len(text) <= README_MAX, f"README.md has {len(text)} characters (at most {README_MAX}): move detail to docs/"
    assert "make demo" in text and "make test" in text
    for page in PAGES:
        assert (ROOT / "docs" / f"{page}.md").is_file(), page
        assert f"docs/{page}.md" in text, f"README.md does not link docs/{page}.md"


def test_every_generated_block_is_what_its_sources_give(tool, rendered):
    stale = tool.write(rendered, check=True)
    assert not stale, "stale generated figures (run `make docs-figures`): " + ", ".join(stale)
    found = {name for p in tool.pages() for name in tool.blocks(p.read_text())}
    assert set(rendered) <= found, f"blocks no page shows: {sorted(set(rendered) - found)}"
    unknown = found - set(rendered) - set(tool.RESULT_BLOCKS)
    assert not unknown, f"blocks without a renderer in tools/doc_figures.py: {sorted(unknown)}"


def test_the_docs_quote_the_shipped_bags_not_typed_figures(tool):
    """Spot check of the rendering itself: the heat bag's compressor outlet pressure error and
    band in the README tour are figures.json's, to the two decimals shown."""
    fig = tool.load_figures()
    v = fig["columns"][tool.HEAT]["signals"]["compressor_outlet_pressure"]
    tour = tool.blocks((ROOT / "README.md").read_text())["tour"]
    assert f"{v['mean_rel_error_pct']:.2f} %" in tour and f"{v['uncertainty_pct']:.2f} %" in tour, tour


def test_figures_json_is_what_the_shipped_bags_and_config_give(tool, cfg):
    """bags/figures.json belongs to the shipped config and bags, and compare on the heat bag
    (baseline and with the hidden effect) gives its figures."""
    import yaml

    from mgt_twin.effects import parse_effects
    from mgt_twin.validation.compare import compare
    fig = tool.load_figures()
    assert fig["config_sha256"] == hashlib.sha256((ROOT / "config" / "micro10.yaml").read_bytes()).hexdigest(), \
        "config/micro10.yaml changed since bags/figures.json was measured: tools/refresh_bag_docs.py"
    meta = yaml.safe_load((ROOT / "bags" / "hot_start_heat" / "metadata.yaml").read_text())
    info = json.loads(meta["rosbag2_bagfile_information"]["custom_data"]["mgt_twin"])
    assert fig["model_commit"] == info["git_commit"], "bags/figures.json names another recording than the bags"
    assert fig["recorded_config_sha256"] == info["config_sha256"], "bags/figures.json names another recording"
    for title in (tool.HEAT, tool.HEAT_FX):
        col = fig["columns"][title]
        res = compare(ROOT / "bags" / col["bag"], cfg, parse_effects(col["effects"]))
        assert res["overall"]["signals_within_uncertainty"] == col["inside"], title
        for name, want in col["signals"].items():
            got = res["signals"][name]
            for key in ("mean_rel_error_pct", "uncertainty_pct"):
                assert got[key] == pytest.approx(want[key], rel=1e-6, abs=1e-9), (title, name, key)
            assert got["within_uncertainty"] == want["within_uncertainty"], (title, name)
            assert len(got["failing_windows"]) == tool._windows(want), (title, name)


def test_machine_blocks_name_where_they_were_measured(tool):
    readme = tool.blocks((ROOT / "README.md").read_text())
    bench = tool.blocks((ROOT / "docs" / "benchmarks.md").read_text())
    assert readme["bench"] == bench["bench"], "README.md and docs/benchmarks.md show different benchmark tables"
    for name, body in (("bench", bench["bench"]), ("bench-diagnosis", bench["bench-diagnosis"]),
                       ("soak", bench["soak"])):
        if "No result recorded" in body:
            assert "tools/doc_figures.py measure" in body or "make docs-bench" in body, (name, body)
            continue
        head = body.strip().splitlines()[0]
        assert "commit" in head, (name, head)
        if "not recorded" not in head:
            assert "cores" in head and "load average" in head, (name, head)


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)
    return {_slug(m.group(1)) for m in re.finditer(r"^#+\s+(.*)$", text, re.M)}


def test_every_relative_link_points_to_a_file_that_exists():
    pages = [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "bags" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    bad = []
    for page in pages:
        text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)      # code blocks hold no links
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):                                # http:, https:, mailto:
                continue
            path, _, frag = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                bad.append(f"{page.relative_to(ROOT)}: {target}")
            elif frag and dest.suffix == ".md" and frag not in _anchors(dest):
                bad.append(f"{page.relative_to(ROOT)}: {target} (no such heading)")
    assert not bad, "broken links: " + "; ".join(bad)


def test_no_line_narrates_the_history():
    """Comments say what and why; which change, issue or branch did what is git log's and
    CHANGELOG.md's (the acceptance command, run from the repository root)."""
    proc = subprocess.run(["git", "grep", "-niE", HISTORY, "--", "mgt_twin", "test", "tools", "README.md", "docs"],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode in (0, 1), proc.stderr
    assert proc.stdout == "", "history in the tree:\n" + proc.stdout


def test_changelog_and_no_raw_results_in_docs():
    log = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in log and "### Added" in log
    assert not sorted((ROOT / "docs").glob("*.json")), "raw benchmark results do not belong in docs/ (regenerate them)"
