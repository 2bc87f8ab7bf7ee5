"""Issue 28, the farm: a user's files next to a compare job's parts are kept, --workers
listens on loopback only, and the documented recipe runs over TLS: a job on a scheduler and
worker started with temporary certificates (made here with the openssl command) completes,
and a client without them, or over plain tcp://, is refused with one clear line."""

import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

bpy = pytest.importorskip("bpy")
distributed = pytest.importorskip("distributed")

from addon import farm  # noqa: E402
from addon.core.imageio import read_png  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "sample_blends" / "gouraud_highlight.blend"
BIN = Path(sys.executable).parent

pytestmark = pytest.mark.slow


def run(*args, env=None, timeout=300):
    env = {**(env if env is not None else os.environ), "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "addon", *map(str, args)], cwd=REPO,
                          env=env, capture_output=True, text=True, timeout=timeout)


def our_lines(stderr):
    return [line for line in stderr.splitlines() if line.startswith("shading_models:")]


def test_compare_on_workers_keeps_a_users_parts_folder(tmp_path):
    out = tmp_path / "out"
    (out / "parts").mkdir(parents=True)
    (out / "parts" / "mine.txt").write_text("the user's")
    result = run("compare", SMALL, "--models", "lambert", "--frequencies", "flat",
                 "--samples", "1", "--resolution", "32x24", "--workers", "1",
                 "--output", out)
    assert result.returncode == 0, result.stderr
    assert (out / "parts" / "mine.txt").read_text() == "the user's"
    assert sorted(p.name for p in out.iterdir()) == [
        "explorer.html", "parts", "report.html", "report.json", "sheet.png"]
    assert [p.name for p in (out / "parts").iterdir()] == ["mine.txt"]


def test_workers_listen_on_loopback_only():
    with farm.local_cluster(1) as cluster:
        with distributed.Client(cluster) as client:
            client.wait_for_workers(1, timeout=120)
            workers = list(client.scheduler_info()["workers"])
        addresses = [cluster.scheduler_address, *workers]
    assert all(a.startswith("tcp://127.0.0.1:") for a in addresses), addresses


def _certificates(folder: Path) -> dict:
    """A throwaway CA and one certificate it signed for 127.0.0.1 (server and client use),
    as Dask's TLS takes them."""
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("the openssl command is not installed")
    ca_key, ca, key, cert = (folder / n for n in ("ca.key", "ca.pem", "key.pem", "cert.pem"))
    request, extensions = folder / "req.csr", folder / "ext.cnf"
    extensions.write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n"
                          "basicConstraints=CA:FALSE\n"
                          "extendedKeyUsage=serverAuth,clientAuth\n")
    for step in ([openssl, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", ca_key,
                  "-out", ca, "-days", "1", "-subj", "/CN=shading-models-test-ca"],
                 [openssl, "req", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out",
                  request, "-subj", "/CN=127.0.0.1"],
                 [openssl, "x509", "-req", "-in", request, "-CA", ca, "-CAkey", ca_key,
                  "-CAcreateserial", "-out", cert, "-days", "1", "-extfile", extensions]):
        subprocess.run(list(map(str, step)), check=True, capture_output=True, timeout=60)
    return {"ca": str(ca), "cert": str(cert), "key": str(key)}


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def tls_farm(tmp_path):
    """A scheduler and one worker, both TLS only, as docs/farm.md starts them."""
    certs = _certificates(tmp_path)
    tls = ["--tls-ca-file", certs["ca"], "--tls-cert", certs["cert"], "--tls-key",
           certs["key"]]
    address = f"tls://127.0.0.1:{_free_port()}"
    env = {**os.environ, "PYTHONPATH": str(REPO),
           "DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION": "True"}
    logs = tmp_path / "logs"
    logs.mkdir()
    started = []
    try:
        started.append(subprocess.Popen(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port",
             address.rpartition(":")[2], "--protocol", "tls", "--no-dashboard", *tls],
            cwd=REPO, env=env, stdout=subprocess.DEVNULL,
            stderr=open(logs / "scheduler.log", "w")))
        started.append(subprocess.Popen(
            [str(BIN / "dask"), "worker", address, "--nworkers", "1", "--nthreads", "1",
             "--no-dashboard", "--host", "127.0.0.1", *tls],
            cwd=REPO, env=env, stdout=subprocess.DEVNULL,
            stderr=open(logs / "worker.log", "w")))
        security = distributed.security.Security(
            tls_ca_file=certs["ca"], tls_client_cert=certs["cert"],
            tls_client_key=certs["key"], require_encryption=True)
        with distributed.Client(address, security=security, timeout="120s") as client:
            client.wait_for_workers(1, timeout=180)
        yield address, certs
    finally:
        for process in reversed(started):
            process.terminate()
            process.wait(timeout=60)


def test_a_job_runs_on_a_tls_scheduler_and_a_client_without_certificates_is_refused(
        tls_farm, tmp_path):
    address, certs = tls_farm
    with_certs = {**os.environ,
                  "DASK_DISTRIBUTED__COMM__TLS__CA_FILE": certs["ca"],
                  "DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT": certs["cert"],
                  "DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY": certs["key"],
                  "DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION": "True"}
    out = tmp_path / "out"
    result = run("render", SMALL, "--models", "lambert,phong", "--resolution", "32x24",
                 "--output", out / "{model}.png", "--scheduler", address, env=with_certs)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["lambert.png", "phong.png"]
    assert read_png(out / "lambert.png").shape == (24, 32, 3)
    assert f"task(s) on 1 worker(s) at {address}" in result.stderr

    without = {k: v for k, v in os.environ.items() if not k.startswith("DASK_")}
    refused = run("render", SMALL, "--resolution", "32x24", "--output",
                  tmp_path / "no" / "x.png", "--scheduler", address, env=without)
    assert refused.returncode == 1, refused.stderr
    (line,) = our_lines(refused.stderr)
    assert "refused: this client has no TLS certificates" in line, line
    assert "DASK_DISTRIBUTED__COMM__TLS__CA_FILE" in line and "Traceback" not in refused.stderr

    plain = run("render", SMALL, "--resolution", "32x24", "--output",
                tmp_path / "no" / "x.png", "--scheduler", address.replace("tls", "tcp"),
                env=without)
    assert plain.returncode == 1, plain.stderr
    (line,) = our_lines(plain.stderr)
    assert "cannot connect" in line and "requires TLS refuses tcp://" in line, line
    assert not (tmp_path / "no").exists()


def test_only_our_temporary_names_are_removed(tmp_path):
    """What a worker killed mid-write leaves (tempfile's names, a file and a folder) goes;
    a file of the user's that merely looks similar stays."""
    import tempfile

    from addon.core.imageio import temporary_prefix

    out = tmp_path / ("n" * 251 + ".png")  # the longest name: its prefix is shortened
    tempfile.mkstemp(prefix=temporary_prefix(out.name), suffix=".tmp", dir=tmp_path)
    tempfile.mkdtemp(prefix=temporary_prefix(out.name), suffix=".tmp", dir=tmp_path)
    mine = tmp_path / f"{temporary_prefix(out.name)}backup.tmp"  # same prefix, not 8 chars
    mine.write_text("the user's")
    farm.remove_temporaries([out])
    assert [p.name for p in tmp_path.iterdir()] == [mine.name]
