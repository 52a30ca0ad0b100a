"""The cluster's open doors closed: a --dask-local cluster listens on loopback only (no
dashboard unless asked), a real cluster is reached over TLS with the certificates given,
and a scheduler URL that is malformed (exit 2) or unreachable (exit 1) is said in one line."""

import os
import time

import pytest
import tomli_w
from conftest import ENV, armtrack, messages, short_base

pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")  # a dependency of distributed

pytestmark = pytest.mark.usefixtures("deadline")


def _sweep_file(tmp_path, samples=2):
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps({"base": short_base(0.5), "controllers": ["afnnc"],
                                   "monte_carlo": {"samples": samples, "seed": 5,
                                                   "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}}}))
    return path


def _listening(pid: int) -> list:
    """``(pid, ip, port)`` of every listening TCP socket of process ``pid`` and its descendants."""
    me = psutil.Process(pid)
    found = []
    for p in [me, *me.children(recursive=True)]:
        try:
            found += [(p.pid, c.laddr.ip, c.laddr.port) for c in p.net_connections(kind="inet")
                      if c.status == psutil.CONN_LISTEN]
        except psutil.NoSuchProcess:
            pass
    return found


def _loopback(ip: str) -> bool:
    import ipaddress

    return ipaddress.ip_address(ip).is_loopback


@pytest.mark.parametrize("dashboard", [False, True])
def test_a_local_cluster_listens_on_loopback_only(dashboard):
    from urllib.error import HTTPError, URLError
    from urllib.request import urlopen

    from armtrack.studies import dask_executor

    client = dask_executor(local_workers=2, dashboard=dashboard)
    try:
        assert len(client.scheduler_info()["workers"]) == 2
        sockets = _listening(os.getpid())
        pages = []
        for _, ip, port in sockets:  # which of them serve the scheduler's pages
            try:
                with urlopen(f"http://{ip}:{port}/info/main/workers.html", timeout=5) as r:
                    pages.append((port, r.status))
            except (HTTPError, URLError, OSError, ValueError):
                pass
            except Exception:  # noqa: BLE001 - a Dask comm port answers no HTTP (http.client's own errors)
                pass
        link = client.dashboard_link if dashboard else None
    finally:
        client.close()
        client.cluster.close()
    assert len(sockets) >= 3  # the scheduler and the two workers at least
    assert [s for s in sockets if not _loopback(s[1])] == []
    if dashboard:
        assert link.startswith("http://127.0.0.1:") and [st for _, st in pages] == [200]
    else:
        assert pages == []  # no page at all: the /info pages of the issue are gone


def test_the_dashboard_is_asked_for_and_its_url_printed_once(tmp_path):
    path = _sweep_file(tmp_path)
    proc = armtrack("sweep", path, "--out", tmp_path / "out", "--dask-local", "1", "--dashboard")
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    said = messages(err, "sweep")
    assert len(said) == 1 and said[0].startswith("armtrack: Dask dashboard at http://127.0.0.1:"), err


# ------------------------------------------------------------------------------ scheduler URLs
@pytest.mark.parametrize("url", ["http://x", "http://127.0.0.1:8786", "garbage", "tcp://", "tcp://host",
                                 "tcp://host:0", "tcp://host:99999", "tcp://host:port", "tcp://h:1/path", "tls://",
                                 "tcp://[::1:8786", "ucx://127.0.0.1:8786"])
def test_a_malformed_scheduler_url_is_one_line_and_exit_2(tmp_path, capsys, url):
    from armtrack.cli import main

    rc = main(["sweep", str(_sweep_file(tmp_path)), "--out", str(tmp_path / "o"), "--scheduler", url])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1 and err.startswith("armtrack: error: --scheduler"), err


def test_scheduler_url_messages(tmp_path, capsys):
    from armtrack.cli import main

    path, out = str(_sweep_file(tmp_path)), str(tmp_path / "o")
    cert = tmp_path / "x.pem"
    cert.write_text("not a certificate")
    cases = [
        (["--scheduler", "http://x"], "--scheduler: expected tcp://HOST:PORT or tls://HOST:PORT, got 'http://x'"),
        (["--scheduler", "tls://127.0.0.1:8786"], "--scheduler tls://127.0.0.1:8786: tls:// needs --tls-ca-file, "
         "--tls-cert and --tls-key (or Dask's config distributed.comm.tls)"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--tls-ca-file", cert, "--tls-cert", cert, "--tls-key", cert],
         "--tls-ca-file, --tls-cert, --tls-key: only with --scheduler tls://HOST:PORT, got --scheduler "
         "tcp://127.0.0.1:8786"),
        (["--scheduler", "tls://127.0.0.1:8786", "--tls-cert", cert], "--tls-cert: give --tls-ca-file and --tls-key too"),
        (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", cert, "--tls-cert", cert, "--tls-key",
          tmp_path / "none.pem"], f"--tls-key: no such file: {tmp_path / 'none.pem'}"),
        (["--dashboard"], "--dashboard: only with --dask-local"),
    ]
    for extra, said in cases:
        rc = main(["sweep", path, "--out", out, *map(str, extra)])
        err = capsys.readouterr().err
        assert rc == 2 and len(err.splitlines()) == 1 and err.startswith(f"armtrack: error: {said}"), (extra, err)
    rc = main(["sweep", path, "--out", out, "--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", str(cert),
               "--tls-cert", str(cert), "--tls-key", str(cert)])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1 and "--tls-ca-file: " in err and "not a PEM CA certificate" in err


def _free_loopback_port() -> int:
    import socket

    with socket.socket() as s:  # bound, never listening, closed: nothing answers there
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_unreachable_scheduler_is_one_line_and_exit_1(tmp_path):
    url = f"tcp://127.0.0.1:{_free_loopback_port()}"
    proc = armtrack("sweep", _sweep_file(tmp_path), "--out", tmp_path / "o", "--scheduler", url,
                    env=dict(ENV, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="2s"))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert err.splitlines() == [f"armtrack: error: cannot reach the Dask scheduler at {url} within 2s "
                                f"(OSError: Timed out trying to connect to {url} after 2 s)"]


def test_tcp_to_another_host_is_warned_in_one_line(tmp_path):
    url = "tcp://192.0.2.1:8786"  # TEST-NET-1 (RFC 5737): never a host; the connection fails
    proc = armtrack("sweep", _sweep_file(tmp_path), "--out", tmp_path / "o", "--scheduler", url,
                    env=dict(ENV, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="2s"))
    _, err = proc.communicate(timeout=120)
    lines = err.splitlines()
    assert proc.returncode == 1 and len(lines) == 2, err
    assert lines[0] == (f"armtrack: warning: --scheduler {url}: tcp:// is unencrypted and unauthenticated (anyone "
                        "who reaches that port can run code on the cluster); use tls:// with --tls-ca-file, "
                        "--tls-cert, --tls-key")
    assert lines[1].startswith("armtrack: error: ") and url in lines[1]


def test_loopback_names():
    from armtrack.studies.execute import is_loopback, scheduler_url

    assert [is_loopback(h) for h in ("localhost", "127.0.0.1", "127.3.2.1", "::1", "10.0.0.1", "example.org",
                                     "192.0.2.1")] == [True, True, True, True, False, False, False]
    assert scheduler_url("tls://[::1]:8786") == ("tls", "::1", 8786)
    assert scheduler_url("tcp://HOST:8786") == ("tcp", "host", 8786)


# ------------------------------------------------------------------------------ TLS
@pytest.fixture
def certificates(tmp_path):
    """A CA, certificate and key (one self-signed pair, Dask's Security.temporary()) as files."""
    from distributed import Security

    pytest.importorskip("cryptography")
    sec = Security.temporary()
    paths = tmp_path / "ca.pem", tmp_path / "cert.pem", tmp_path / "key.pem"
    for p, text in zip(paths, (sec.tls_ca_file, sec.tls_client_cert, sec.tls_client_key)):
        p.write_text(text)
        p.chmod(0o600)
    return paths


def test_a_sweep_on_a_tls_cluster(tmp_path, external, certificates):
    cl = external(nanny=False, tls=certificates)
    url = cl.address
    assert url.startswith("tls://127.0.0.1:")
    path = _sweep_file(tmp_path)
    ca, cert, key = map(str, certificates)
    proc = armtrack("sweep", path, "--out", tmp_path / "cli", "--scheduler", url, "--tls-ca-file", ca,
                    "--tls-cert", cert, "--tls-key", key)
    stdout, err = proc.communicate(timeout=300)
    assert proc.returncode == 0 and messages(err, "sweep") == [], err
    assert stdout.startswith("2 of 2 runs in ")
    # the same from Dask's own config (here its environment variables), no option given
    tls_env = dict(ENV, DASK_DISTRIBUTED__COMM__TLS__CA_FILE=ca, DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT=cert,
                   DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY=key)
    proc = armtrack("sweep", _sweep_file(tmp_path, samples=3), "--out", tmp_path / "config", "--scheduler", url,
                    env=tls_env)
    stdout, err = proc.communicate(timeout=300)
    assert proc.returncode == 0 and messages(err, "sweep") == [], err
    assert stdout.startswith("3 of 3 runs in ")
    # plain TCP to the TLS scheduler, and TLS with certificates it does not trust: refused
    # in one line each, exit 1 (the machine is not reached), nothing stored
    plain = url.replace("tls://", "tcp://")
    strangers = tmp_path / "strangers"
    strangers.mkdir()
    from distributed import Security

    other = Security.temporary()
    for name, text in (("ca.pem", other.tls_ca_file), ("cert.pem", other.tls_client_cert),
                       ("key.pem", other.tls_client_key)):
        (strangers / name).write_text(text)
    short = dict(ENV, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="3s")
    for args in (["--scheduler", plain],
                 ["--scheduler", url, "--tls-ca-file", strangers / "ca.pem", "--tls-cert", strangers / "cert.pem",
                  "--tls-key", strangers / "key.pem"]):
        proc = armtrack("sweep", path, "--out", tmp_path / "refused", *args, env=short)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 1 and len(err.splitlines()) == 1, err
        assert err.startswith("armtrack: error: ") and "Traceback" not in err
    assert not (tmp_path / "refused" / "runs.sqlite").exists()


def test_the_resume_command_keeps_the_cluster_options():
    from armtrack.cli import build_parser
    from armtrack.cli._shared import resume_command

    args = build_parser().parse_args(["sweep", "f.toml", "--out", "o", "--scheduler", "tls://h:1", "--tls-ca-file",
                                      "ca.pem", "--tls-cert", "c.pem", "--tls-key", "k.pem"])
    assert resume_command(args, "sweep", "f.toml") == ("armtrack sweep f.toml --out o --scheduler tls://h:1 "
                                                       "--tls-ca-file ca.pem --tls-cert c.pem --tls-key k.pem")
    args = build_parser().parse_args(["tune", "t.toml", "--out", "o", "--dask-local", "2", "--dashboard"])
    assert resume_command(args, "tune", "t.toml") == "armtrack tune t.toml --out o --dask-local 2 --dashboard"
