"""A campaign on an authenticated cluster: a real ``dask scheduler`` on tls://127.0.0.1
and two ``dask worker`` processes, all with certificates signed by a CA made here
(the openssl command line). The campaign with the client's certificate
(--tls-ca-file --tls-cert --tls-key) gives the local cluster's table, row for row; a
client without one is refused in one line, exit 2, no traceback."""
import json
import subprocess
import time

import pytest

from support.clusters import WAIT, _end, _session, finished, heli_cosim
from support.collect import rows_in
from support.system import need_program

RUNS = 20
CAMPAIGN = ["montecarlo", "--native", "--runs", str(RUNS), "--seed", "5", "--stop-time", "5"]


def make_certificates(folder):
    """A CA and one certificate for 127.0.0.1 signed by it (server and client alike), by
    the openssl command line."""
    openssl = need_program("openssl")
    paths = {"ca": folder / "ca.pem", "cert": folder / "cert.pem", "key": folder / "key.pem"}
    ca_key, csr, ext = folder / "ca-key.pem", folder / "cert.csr", folder / "ext.cnf"
    ext.write_text("subjectAltName = IP:127.0.0.1\nbasicConstraints = CA:FALSE\n")
    for command in (
            ["req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", ca_key, "-out",
             paths["ca"], "-days", "1", "-subj", "/CN=heli-cosim test CA"],
            ["req", "-newkey", "rsa:2048", "-nodes", "-keyout", paths["key"], "-out", csr,
             "-subj", "/CN=127.0.0.1"],
            ["x509", "-req", "-in", csr, "-CA", paths["ca"], "-CAkey", ca_key,
             "-CAcreateserial", "-out", paths["cert"], "-days", "1", "-extfile", ext]):
        subprocess.run([openssl, *map(str, command)], check=True, capture_output=True)
    return paths


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tls")
    certs = make_certificates(folder)
    tls = ["--tls-ca-file", certs["ca"], "--tls-cert", certs["cert"], "--tls-key", certs["key"]]
    log = open(folder / "dask.log", "wb")
    info = folder / "scheduler.json"
    processes = [_session("-m", "dask", "scheduler", "--host", "tls://127.0.0.1", "--port",
                          "0", "--protocol", "tls", "--no-dashboard", "--scheduler-file",
                          info, *tls, log=log)]
    try:
        deadline = time.monotonic() + WAIT
        while not info.is_file() or not info.read_text().strip().endswith("}"):
            assert time.monotonic() < deadline, (folder / "dask.log").read_text()[-3000:]
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tls://127.0.0.1:")
        for i in range(2):
            processes.append(_session("-m", "dask", "worker", address, "--host", "127.0.0.1",
                                      "--nthreads", "1", "--nworkers", "1", "--nanny",
                                      "--no-dashboard", "--name", f"tls-{i}",
                                      "--death-timeout", "60", *tls, log=log))
        from distributed import Client
        from heli_cosim.campaigns.cluster import security_of
        with Client(address, security=security_of((certs["ca"], certs["cert"], certs["key"])),
                    timeout="30s") as client:
            while len(client.nthreads()) != 2:
                assert time.monotonic() < deadline, (folder / "dask.log").read_text()[-3000:]
                time.sleep(0.2)
        yield address, tls
    finally:
        for process in reversed(processes):
            _end(process)
        log.close()


def test_the_campaign_with_certificates_gives_the_local_table(tls_cluster, tmp_path):
    address, tls = tls_cluster
    finished(heli_cosim(*CAMPAIGN, "--workers", "2", "--out", tmp_path / "local"))
    finished(heli_cosim(*CAMPAIGN, "--scheduler", address, *tls, "--out", tmp_path / "tls"))
    local = rows_in(tmp_path / "local" / "runs.csv")
    remote = rows_in(tmp_path / "tls" / "runs.csv")
    assert len(local) == RUNS and remote == local


def test_a_client_without_the_certificate_is_refused_in_one_line(tls_cluster, tmp_path):
    address, tls = tls_cluster
    process = heli_cosim(*CAMPAIGN, "--scheduler", address, "--out", tmp_path / "no")
    out, err = process.communicate(timeout=WAIT)
    assert process.returncode == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"--scheduler {address}: cannot connect" in err and "--tls-cert" in err
