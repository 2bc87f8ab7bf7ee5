"""``render``, ``compare`` and ``shade`` on Dask distributed (``--scheduler ADDRESS`` or
``--workers N``): each cell of the job is one task, run by a worker process in its own
Blender (the bpy module), with a fresh copy of the file opened for every task.

    render    a task per file written: model x frequency x frame
    compare   a task per software cell and one for the Cycles reference; each writes its
              linear image into a folder made for the job (<output>/.parts.XXXX.tmp) and the
              client assembles the sheet, the HTML and the JSON with the same function as
              a run in one process (``blender.compare.assemble``), then removes that folder
    shade     a task per .blend file (the software pass, the file saved)

The client validates the whole job first (the same code as without a farm), then submits
the tasks, shows "[done/total]" and failures on stderr while it waits, and puts the report
together in the same order as the run in one process.

Faults: a task whose worker dies (killed, out of memory, Blender crashed) is given to
another worker until ``ALLOWED_FAILURES`` workers died with it (Dask's
``distributed.scheduler.allowed-failures``); a task that raises is run ``RETRIES`` more
times (``retries=``); a cell's own error (a bad file on that worker, a failed render) is
returned, not retried. A cell that fails for good is reported (FAILED in the sheet, an
'error' in the JSON, exit code 1) and the rest of the job completes. Every file is
written under a temporary name and renamed; temporary names a killed worker left behind
are removed when the job ends; Ctrl+C cancels the job's tasks.

Workers are processes with one thread each (bpy is one global state per process, and a
lock here keeps it to one task at a time even on a worker started with more threads).
This module is imported only by the command line when a farm option is given: the
extension never imports Dask inside Blender.
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import logging
import os
import shutil
import socket
import tempfile
import threading
import time
import uuid
from pathlib import Path

import distributed
import numpy as np

from . import jobs
from .core.console import stdout_to_stderr
from .core.imageio import exr_rgba, read_exr, temporary_prefix, write_exr
from .core import models as model_files
from .core.frequencies import SOFTWARE as SOFTWARE_FREQUENCIES

#: A task that raises (the worker's machinery, not the cell: a cell's own error is
#: returned and not retried) runs this many more times.
RETRIES = 2
#: A task is given to another worker after its worker died, until this many workers died
#: running it (distributed.scheduler.allowed-failures, set for --workers; on a farm it is
#: the scheduler's setting, docs/farm.md).
ALLOWED_FAILURES = 2
#: Fault injection for the tests and docs/farm.md: "fail:NAME" makes the task called NAME
#: raise on every try, "die:NAME" makes its worker process exit (as if killed), on workers
#: whose environment has it. NAME as in the progress lines ("lambert flat frame 1").
FAULT_VARIABLE = "SHADING_MODELS_FARM_FAULT"

_BLENDER = threading.Lock()
_models_dirs = ()


# --------------------------------------------------------------------------- on a worker

def run_task(task: dict) -> dict:
    """Run one cell in this worker's Blender: {'kind', 'name', 'args' (the command's
    argparse Namespace for that one cell), ...}. Returns the cell's result with
    'task_seconds', 'blender' (version) and 'worker' (host:pid); a cell's error is
    returned as {'error': message}."""
    _inject_fault(task["name"])
    with _BLENDER, stdout_to_stderr():  # stdout is the client's (--json) on --workers
        start, bpy = time.perf_counter(), None
        try:
            _wheel_first()
            bpy = jobs.need_bpy(f"a {task['kind']} task")
            _use_models_dirs(task["args"].models_dir)
            result = _RUNNERS[task["kind"]](task)
        except jobs.CliError as exc:
            result = {"error": str(exc)}
        except (ValueError, KeyError, OSError, RuntimeError) as exc:
            lines = str(exc).strip().splitlines()
            result = {"error": f"{type(exc).__name__}: {lines[-1] if lines else ''}"}
        result.update(task_seconds=time.perf_counter() - start,
                      blender=bpy.app.version_string if bpy is not None else None,
                      worker=f"{socket.gethostname()}:{os.getpid()}")
        return result


def _wheel_first() -> None:
    """Before this process imports bpy: a worker spawned by a client that had imported it
    inherits its sys.path, where Blender's scripts/modules (inside the wheel's folder) hold
    a ``bpy`` package, the Python half, that would shadow the wheel (No module named
    '_bpy'). Those entries go; Blender puts them back when it starts."""
    import sys

    if "bpy" not in sys.modules:
        sys.path[:] = [p for p in sys.path if "bpy" not in Path(p or ".").parts]


def _inject_fault(name: str) -> None:
    for spec in os.environ.get(FAULT_VARIABLE, "").split(","):
        kind, _, target = spec.partition(":")
        if target == name and kind == "die":
            os._exit(70)
        if target == name and kind == "fail":
            raise RuntimeError(f"fault injected into {name} ({FAULT_VARIABLE})")


def _use_models_dirs(folders) -> None:
    """The job's --models-dir on this worker (a worker may serve several jobs)."""
    global _models_dirs
    if tuple(folders) != _models_dirs:
        model_files.set_user_folders("session", folders)
        _models_dirs = tuple(folders)


def _render_task(task) -> dict:
    """One file: the job of the task's one cell, made as the client made the whole job."""
    from .blender.batch import render as br

    return {"row": br.render_jobs(jobs.render_job(task["args"], check_folders=False))[0]}


def _compare_task(task) -> dict:
    from .blender.batch import compare as bc

    args = task["args"]
    models = bc.resolve_models(jobs.parse_models(args.models))
    frequencies = jobs.parse_frequencies(args.frequencies)
    params = jobs.parse_params(args.param, [m.id for m in models], colorbands=True)
    scene, label = jobs.open_file(args.file)
    params = jobs.resolve_band_references(params, [m.id for m in models], label)
    objects, camera = jobs.scene_parts(args, scene)
    data = bc.SceneData(scene, objects, camera)
    if not data.meshes:
        raise ValueError("none of the chosen objects has geometry to render")
    if task["kind"] == "reference":
        rgb, alpha, seconds = bc.render_reference(data, args.samples)
        write_exr(task["part"], np.dstack([rgb, alpha]))
        return {"seconds": seconds}
    cell = bc.software_render(data, models[0], frequencies[0], params)
    write_exr(task["part"], np.dstack([cell.image, cell.covered.astype(np.float32)]))
    return {"seconds": cell.seconds, "bad": cell.bad}


def _shade_task(task) -> dict:
    return {"report": jobs.shade_file(task["args"], task["file"])}


_RUNNERS = {"render": _render_task, "cell": _compare_task, "reference": _compare_task,
            "shade": _shade_task}


# --------------------------------------------------------------------------- the client

@contextlib.contextmanager
def connect(args, say):
    """A Dask client: on a LocalCluster of --workers N processes made for the job (closed
    after it), or on the running scheduler at --scheduler ADDRESS."""
    cluster = None
    if args.workers:
        say(f"farm: starting {args.workers} local worker process(es)")
        cluster = local_cluster(args.workers)
        client = distributed.Client(cluster)
        client.register_plugin(LeaveInterruptsToTheClient())
    else:
        if not args.scheduler.startswith(("tls://", "inproc://")) and \
                not _loopback(args.scheduler):
            say(f"farm: warning: {args.scheduler} is not encrypted or authenticated: anyone "
                "who can reach its port can run code on its workers; use tls:// with "
                "certificates (docs/farm.md)")
        client = _client(args.scheduler)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


#: Dask's settings for a client's TLS certificates, as environment variables.
TLS_VARIABLES = ("DASK_DISTRIBUTED__COMM__TLS__CA_FILE",
                 "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT",
                 "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY")


def _client(address):
    """A Client of the scheduler at ``address``; a refusal (no certificates for tls://,
    a tcp:// client to a TLS scheduler, a wrong certificate, nothing listening) is one
    CliError line with what to do."""
    try:
        return distributed.Client(address, timeout="10s")
    except TypeError as exc:  # Dask's way of saying tls:// without certificates
        if "ssl_context" not in str(exc):
            raise
        raise jobs.CliError(f"--scheduler {address}: refused: this client has no TLS "
                            f"certificates; set {', '.join(TLS_VARIABLES)} "
                            "(docs/farm.md)", 1) from None
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        hint = ("" if address.startswith("tls://") else
                " (a scheduler that requires TLS refuses tcp://: give tls:// and the "
                "certificates, docs/farm.md)")
        raise jobs.CliError(f"--scheduler {address}: cannot connect: {reason}{hint}",
                            1) from None


def _loopback(address: str) -> bool:
    host = address.partition("://")[2].rpartition(":")[0].strip("[]")
    return host in ("127.0.0.1", "localhost", "::1")


class LeaveInterruptsToTheClient(distributed.WorkerPlugin):
    """Ctrl+C in a terminal reaches every process of its group: the local workers leave it
    to the client, which cancels the tasks and stops them (instead of each printing a
    traceback). Registered for --workers only: a farm's workers keep their own Ctrl+C."""

    def setup(self, worker):
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_cluster(workers: int):
    """A LocalCluster of ``workers`` processes (one thread each, restarted by their nanny
    when they die), whose scheduler gives a task to another worker ALLOWED_FAILURES times."""
    return distributed.LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True,
        # loopback only: Dask runs what it is sent, so the job's own scheduler and workers
        # must not be reachable from the network (their ports are free ones)
        host="127.0.0.1", dashboard_address="127.0.0.1:0",
        silence_logs=logging.CRITICAL,
        scheduler_kwargs={"allowed_failures": ALLOWED_FAILURES, "dashboard": False})


def task_args(args, **changes) -> argparse.Namespace:
    """The command's options for a task: paths absolute (a worker's folder is not the
    client's; on a farm every machine sees the files at the same paths), no farm, quiet."""
    from .blender.batch import files

    task = argparse.Namespace(**vars(args))
    task.scheduler = task.workers = None
    task.quiet, task.json = True, False
    task.run = None
    task.models_dir = [str(Path(d).expanduser().resolve()) for d in args.models_dir]
    current = files.current_path()
    if current is not None:
        task.file = str(current.resolve())
    if getattr(args, "output", None):
        task.output = str(Path(args.output).absolute())
    for name, value in changes.items():
        setattr(task, name, value)
    return task


def run_tasks(args, tasks, say, outputs) -> list:
    """Submit ``tasks`` (see run_task), wait showing progress, return their results in
    order (a failure as {'error': ...}). ``outputs``: every file the job may write, whose
    temporary names are removed at the end (a worker killed mid-write leaves one)."""
    import bpy

    version = bpy.app.version_string
    results = [None] * len(tasks)
    try:
        with connect(args, say) as client:
            workers = len(client.scheduler_info().get("workers", {}))
            say(f"farm: {len(tasks)} task(s) on {workers} worker(s) at "
                f"{client.scheduler.address}")
            token = uuid.uuid4().hex[:8]
            futures = [client.submit(run_task, task, key=f"sm-{token}-{k}", retries=RETRIES,
                                     pure=False) for k, task in enumerate(tasks)]
            order = {future.key: k for k, future in enumerate(futures)}
            done = failed = 0
            try:
                for future in distributed.as_completed(futures):
                    k = order[future.key]
                    result = _outcome(future)
                    if result.get("blender") not in (None, version):
                        result["error"] = (f"the worker runs Blender {result['blender']}, the "
                                           f"client {version}: results would differ")
                    results[k] = result
                    done += 1
                    failed += bool(result.get("error"))
                    what = (f"FAILED: {result['error']}" if result.get("error") else
                            f"{result['task_seconds']:.2f} s on {result['worker']}")
                    say(f"[{done}/{len(tasks)}] {tasks[k]['name']}: {what}"
                        + (f" ({failed} failed)" if failed else ""))
            except KeyboardInterrupt:
                say(f"farm: interrupted ({done} of {len(tasks)} task(s) done): cancelling the rest")
                client.cancel(futures, force=True)
                raise
    finally:
        remove_temporaries(outputs)
    return results


def _outcome(future) -> dict:
    try:
        return future.result()
    except distributed.KilledWorker:
        return {"error": f"its worker died {ALLOWED_FAILURES + 1} times (killed, out of "
                         "memory or Blender crashed)"}
    except Exception as exc:  # what the task raised on its last try, as Dask gives it back
        return {"error": _first_line(exc) + (f" ({_first_line(exc.__cause__)})"
                                             if exc.__cause__ is not None else "")}


def _first_line(exc) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0] if lines else ''}"


def remove_temporaries(paths) -> None:
    """Remove the temporary names (``.NAME.xxxxxxxx.tmp``, files or folders) next to
    ``paths`` that atomic writes leave when their process is killed mid-write. Only names
    of exactly that form (tempfile's 8 random characters) match: a file of the user's
    such as ``.sheet.png.backup.tmp`` is not ours and stays."""
    for path in map(Path, paths):
        pattern = f"{glob.escape(temporary_prefix(path.name))}{'[a-z0-9_]' * 8}.tmp"
        for junk in path.parent.glob(pattern) if path.parent.is_dir() else ():
            if junk.is_dir():
                shutil.rmtree(junk, ignore_errors=True)
            else:
                with contextlib.suppress(OSError):
                    junk.unlink()


# --------------------------------------------------------------------------- the commands

def render(args, job) -> list:
    """``render`` on the farm: a task per file of ``job`` (a ``blender.render.RenderJob``,
    checked by the client), each the same job narrowed to its one cell on the worker; the
    rows render_jobs returns, in its order (``job.cells()``); a file that failed is a row
    with 'error'."""
    cells = job.cells()
    tasks = [{"kind": "render", "name": f"{m} {f} frame {t}",
              "args": task_args(args, models=[m], frequencies=[f], frames=str(t), yes=True)}
             for t, m, f in cells]
    paths = [job.path(m, f, t) for t, m, f in cells]
    results = run_tasks(args, tasks, job.report, paths)
    rows = []
    for (frame, model, frequency), path, result in zip(cells, paths, results):
        row = result.get("row") or {"model": model, "frequency": frequency, "frame": frame,
                                    "error": result.get("error", "no result")}
        rows.append({**row, "path": str(path), "task_seconds": result.get("task_seconds"),
                     "worker": result.get("worker")})
    return rows


def compare(args, scene, objects, camera, models, frequencies, params, out, label, say) -> dict:
    """``compare`` on the farm: the reference and every cell as tasks writing parts, then
    the sheet, the HTML and the JSON by ``blender.compare.assemble``."""
    from .blender.batch import compare as bc

    data = bc.SceneData(scene, objects, camera)
    if not data.meshes:
        raise ValueError("none of the chosen objects has geometry to render")
    # The parts go to a folder made fresh for this job (a unique name; a folder of the
    # user's called parts/ is never touched): removed after the assembly, as it is ours.
    parts = Path(tempfile.mkdtemp(prefix=".parts.", suffix=".tmp", dir=out))
    try:
        return _compare_in(args, data, parts, models, frequencies, params, out, label, say)
    finally:
        shutil.rmtree(parts, ignore_errors=True)


def _compare_in(args, data, parts, models, frequencies, params, out, label, say) -> dict:
    from .blender.batch import compare as bc

    tasks = [{"kind": "reference", "name": "reference", "args": task_args(args),
              "part": str(parts / "reference.exr")}]
    for model in models:
        for frequency in frequencies:
            tasks.append({"kind": "cell", "name": f"{model} {frequency}",
                          "key": (model, frequency),
                          "part": str(parts / f"{model}_{frequency}.exr"),
                          "args": task_args(args, models=[model], frequencies=[frequency])})
    outputs = [t["part"] for t in tasks] + [out / n for n in ("sheet.png", "report.html",
                                                                "report.json")]
    results = run_tasks(args, tasks, say, outputs)
    reference_error = results[0].get("error")
    cam = data.camera
    if reference_error is None:
        reference, alpha = exr_rgba(read_exr(tasks[0]["part"]))
    else:
        reference = np.zeros((cam.resolution_y, cam.resolution_x, 3), np.float32)
        alpha = np.zeros(reference.shape[:2], np.float32)
    ref_covered = alpha > bc.COVERED_ALPHA
    cells = {}
    for task, result in zip(tasks[1:], results[1:]):
        model, frequency = task["key"]
        if result.get("error"):
            cells[task["key"]] = bc.failed_entry(model, frequency, result["error"])
            continue
        image, covered = exr_rgba(read_exr(task["part"]))
        cell = bc.Cell(image, covered > 0.5, None, result["seconds"], result["bad"])
        cells[task["key"]] = bc.cell_entry(model, frequency, cell, reference, ref_covered)
    start = time.perf_counter()
    failures = [{"task": t["name"], "error": r["error"]} for t, r in zip(tasks, results)
                if r.get("error")]
    report = bc.assemble(
        data, models, frequencies, cells, reference, alpha, results[0].get("seconds"), out,
        samples=args.samples, params=params, heat_maps=args.heatmaps,
        incidence=args.incidence, file_label=label, view_transform=args.view_transform,
        linear_exr=args.linear_exr, reference_error=reference_error, report=say,
        extra={"farm": {"scheduler": args.scheduler, "workers": args.workers,
                        "tasks": len(tasks), "failures": failures,
                        "task_seconds": sum(r.get("task_seconds", 0.0) for r in results)}})
    say(f"farm: sheet, HTML and JSON assembled in {time.perf_counter() - start:.2f} s")
    return report


def shade(args, files, say) -> list:
    """``shade`` on the farm: a task per file; the reports in the order of ``files``."""
    import bpy

    models = jobs.parse_models([args.model])  # bad usage is refused before any task
    jobs.parse_frequencies([args.frequency], SOFTWARE_FREQUENCIES)
    jobs.parse_params(args.param, models, colorbands=True)
    if files == [None]:
        if not bpy.data.filepath:
            raise jobs.CliError(f"give a .blend file (or run as blender -b FILE -c "
                               f"{jobs.PROG} ...)")
        files = [bpy.data.filepath]
    tasks = [{"kind": "shade", "name": Path(f).name, "file": str(Path(f).resolve()),
              "args": task_args(args)} for f in files]
    targets = [Path(args.output) if args.output else Path(t["file"]) for t in tasks]
    results = run_tasks(args, tasks, say, targets)
    return [r.get("report") or {"file": t["name"], "error": r.get("error", "no result")}
            for t, r in zip(tasks, results)]
