"""Jobs on Dask (addon.farm): render and compare with --scheduler / --workers give what the
run in one process gives; a worker killed mid-job, a cell that always fails and Ctrl+C on
the client leave complete, correct files only. The CLI runs as a user runs it (a fresh
``python -m addon`` process); one LocalCluster of 2 workers serves the module."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
distributed = pytest.importorskip("distributed")

from addon import farm  # noqa: E402
from addon.core.imageio import read_exr, read_png  # noqa: E402
from addon.core.sheet import FAILED_CELL  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "sample_blends" / "lookdev.blend"
#: 2 models x 3 frequencies x 3 frames: 18 small files, long enough to kill a worker in.
RENDER = ["render", SAMPLE, "--models", "lambert,blinn_phong", "--frequencies",
          "flat,gouraud,phong", "--frames", "1-3", "--resolution", "120x90"]
#: Cycles with node-group materials (phong) and the software pass's attributes (gouraud).
CYCLES = ["render", SAMPLE, "--engine", "cycles", "--samples", "2", "--models",
          "lambert,blinn_phong", "--frequencies", "phong,gouraud", "--resolution", "48x36"]
COMPARE = ["compare", SAMPLE, "--models", "lambert,blinn_phong", "--frequencies", "flat,phong",
           "--samples", "4", "--resolution", "64x48"]

pytestmark = pytest.mark.slow


def command(*args):
    return [sys.executable, "-m", "addon", *map(str, args)]


def run(*args, timeout=300):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(command(*args), cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)


def pattern(folder):
    return str(folder / "{model}_{frequency}_####.png")


def listing(folder):
    return sorted(p.name for p in Path(folder).iterdir())


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes and a client of the test's own."""
    with farm.local_cluster(2) as cluster, distributed.Client(cluster) as client:
        yield cluster.scheduler_address, client


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The render and the comparison in one process, as without a farm."""
    out = tmp_path_factory.mktemp("local")
    rendered = run(*RENDER, "--output", pattern(out / "render"))
    assert rendered.returncode == 0, rendered.stderr
    compared = run(*COMPARE, "--output", out / "compare")
    assert compared.returncode == 0, compared.stderr
    cycles = run(*CYCLES, "--output", out / "cycles" / "{model}_{frequency}_####.exr")
    assert cycles.returncode == 0, cycles.stderr
    return out


def same_renders(folder, local):
    assert listing(folder) == listing(local / "render")
    for name in listing(folder):
        assert (folder / name).read_bytes() == (local / "render" / name).read_bytes(), name


def images_of(report_html):
    """The PNGs of an HTML report (reference and cells) except the sheet's (its labels
    carry times)."""
    text = Path(report_html).read_text()
    found = re.findall(r'<img alt="([^"]*)"[^>]*src="data:image/png;base64,([^"]+)"', text)
    return {alt: data for alt, data in found if alt != "comparison sheet"}


def test_extension_never_imports_dask():
    script = ("import sys, addon; addon.register(); import addon.cli, addon.api; "
              "addon.unregister(); "
              "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')),"
              " flush=True); import os; os._exit(0)")  # bpy 4.2 may crash in interpreter exit
    result = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True,
                            text=True, env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"


def test_jobs_on_the_cluster_equal_the_local_run(cluster, local, tmp_path):
    address, _ = cluster
    rendered = run(*RENDER, "--output", pattern(tmp_path / "render"), "--scheduler", address,
                   "--json")
    assert rendered.returncode == 0, rendered.stderr
    same_renders(tmp_path / "render", local)
    rows = json.loads(rendered.stdout)["renders"]
    assert [(r["model"], r["frequency"], r["frame"]) for r in rows] == \
        [(m, f, t) for t in (1, 2, 3) for m in ("lambert", "blinn_phong")
         for f in ("flat", "gouraud", "phong")]  # the local run's order
    assert "[18/18]" in rendered.stderr

    # Blender's engines: the same pixels (the files' metadata holds the date they were made)
    cycles = run(*CYCLES, "--output", tmp_path / "cycles" / "{model}_{frequency}_####.exr",
                 "--scheduler", address)
    assert cycles.returncode == 0, cycles.stderr
    assert listing(tmp_path / "cycles") == listing(local / "cycles")
    for name in listing(local / "cycles"):
        ours, theirs = (read_exr(p / "cycles" / name) for p in (tmp_path, local))
        assert ours.keys() == theirs.keys()
        assert all((ours[c] == theirs[c]).all() for c in ours), name

    compared = run(*COMPARE, "--output", tmp_path / "compare", "--scheduler", address)
    assert compared.returncode == 0, compared.stderr
    assert listing(tmp_path / "compare") == ["explorer.html", "report.html", "report.json",
                                            "sheet.png"]
    ours = json.loads((tmp_path / "compare" / "report.json").read_text())
    theirs = json.loads((local / "compare" / "report.json").read_text())
    keys = ("model", "frequency", "rmse", "max", "pixels", "bad")
    assert [{k: c[k] for k in keys} for c in ours["cells"]] == \
        [{k: c[k] for k in keys} for c in theirs["cells"]]
    assert ours["reference"]["pixels"] == theirs["reference"]["pixels"]
    # the Cycles reference (fixed seed) and every cell, pixel for pixel
    assert images_of(tmp_path / "compare" / "report.html") == \
        images_of(local / "compare" / "report.html")
    assert ours["farm"]["tasks"] == 5 and ours["farm"]["failures"] == []
    sheet, local_sheet = (read_png(p / "compare" / "sheet.png") for p in (tmp_path, local))
    assert sheet.shape == local_sheet.shape


def test_a_worker_killed_mid_job_still_gives_the_whole_output(cluster, local, tmp_path):
    address, client = cluster
    out = tmp_path / "render"
    killed = []

    def kill_a_busy_worker():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            busy = {w: keys for w, keys in client.processing().items() if keys}
            if busy and out.is_dir() and any(out.glob("*.png")):
                worker = next(iter(busy))
                pid = client.run(os.getpid, workers=[worker])[worker]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.02)

    killer = threading.Thread(target=kill_a_busy_worker)
    killer.start()
    result = run(*RENDER, "--output", pattern(out), "--scheduler", address)
    killer.join()
    assert killed, "no worker was busy while the job ran"
    assert result.returncode == 0, result.stderr
    same_renders(out, local)  # complete and identical, no temporary names left
    client.wait_for_workers(2, timeout=60)


def test_a_cell_that_always_fails_is_reported_and_the_rest_completes(cluster, local, tmp_path):
    address, client = cluster
    # a lambda: pickled by value, so it sets the worker's own os.environ
    client.run(lambda: os.environ.update({farm.FAULT_VARIABLE: "fail:lambert phong"}))
    try:
        result = run(*COMPARE, "--output", tmp_path, "--scheduler", address)
    finally:
        client.run(lambda: os.environ.pop(farm.FAULT_VARIABLE, None))
    assert result.returncode == 1, result.stderr
    assert "lambert phong: FAILED" in result.stderr
    assert listing(tmp_path) == ["explorer.html", "report.html", "report.json", "sheet.png"]
    report = json.loads((tmp_path / "report.json").read_text())
    cells = {(c["model"], c["frequency"]): c for c in report["cells"]}
    assert "fault injected" in cells[("lambert", "phong")]["error"]
    assert cells[("lambert", "phong")]["rmse"] is None
    assert [f["task"] for f in report["farm"]["failures"]] == ["lambert phong"]
    local_cells = {(c["model"], c["frequency"]): c for c in
                   json.loads((local / "compare" / "report.json").read_text())["cells"]}
    for key, cell in cells.items():
        if key != ("lambert", "phong"):
            assert "error" not in cell and cell["rmse"] == local_cells[key]["rmse"]
    assert "FAILED: RuntimeError" in (tmp_path / "report.html").read_text()
    sheet = read_png(tmp_path / "sheet.png")
    assert (sheet[..., :3] == FAILED_CELL).all(-1).sum() > 1000  # the FAILED square


def test_ctrl_c_on_the_client_leaves_only_complete_files(local, tmp_path):
    out = tmp_path / "render"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    longer = [*RENDER[:-3], "1-12", *RENDER[-2:]]  # 72 files: still running when stopped
    client = subprocess.Popen(command(*longer, "--output", pattern(out), "--workers", "2"),
                              cwd=REPO, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True,  # Ctrl+C as in a terminal,
                              # also when the suite runs as a background job (SIGINT ignored)
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out.is_dir() and any(out.glob("*.png"))):
        time.sleep(0.02)
    client.send_signal(signal.SIGINT)
    _, stderr = client.communicate(timeout=120)
    assert client.returncode == 1, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    names = listing(out)
    assert 0 < len(names) < 72, names
    assert all(n.endswith(".png") and not n.startswith(".") for n in names), names
    for name in names:  # every file there is whole, and what the local run wrote
        assert read_png(out / name).shape == (90, 120, 3)
        if (local / "render" / name).exists():
            assert (out / name).read_bytes() == (local / "render" / name).read_bytes(), name


def gouraud_colors(path):
    bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False)
    out = {}
    for obj in bpy.data.objects:
        attribute = obj.data.attributes.get("sm_gouraud") if obj.type == "MESH" else None
        if attribute is not None:
            values = np.empty(len(attribute.data) * 4, np.float32)
            attribute.data.foreach_get("color", values)
            out[obj.name] = values
    return out


def test_shade_several_files_on_the_cluster(cluster, tmp_path):
    address, _ = cluster
    sample = REPO / "sample_blends" / "flat_vs_smooth.blend"
    files = [tmp_path / f"{name}.blend" for name in ("local", "a", "b")]
    for path in files:
        shutil.copyfile(sample, path)
    local = run("shade", files[0], "--model", "lambert")
    assert local.returncode == 0, local.stderr
    result = run("shade", files[1], files[2], "--model", "lambert", "--scheduler", address,
                 "--json")
    assert result.returncode == 0, result.stderr
    reports = json.loads(result.stdout)["files"]
    assert [r["file"] for r in reports] == ["a.blend", "b.blend"]
    assert all(o["status"] == "done" for r in reports for o in r["objects"])
    assert listing(tmp_path) == ["a.blend", "b.blend", "local.blend"]
    expected = gouraud_colors(files[0])
    assert set(expected) == {"Flat", "Smooth"}
    for path in files[1:]:
        colors = gouraud_colors(path)
        assert colors.keys() == expected.keys()
        assert all(np.array_equal(colors[k], expected[k]) for k in expected)
