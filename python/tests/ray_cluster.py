"""A real local Ray cluster for the tests and the scaling measurement:
`ray start --head --num-cpus 1` and more nodes by `ray start --address ...
--num-cpus 1`, all on 127.0.0.1, stopped at the end, also on failure.

Ray 2.60's `ray start` asks for an authentication token (`ray
get-auth-token --generate`), and every client of the cluster (the other
nodes, the driver) for the token mode, which Ray reads when it is
imported: import this module before `ray`."""

import contextlib
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import tempfile
import time

os.environ["RAY_AUTH_MODE"] = "token"
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

OBJECT_STORE = str(200 * 2**20)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_cli() -> str:
    exe = pathlib.Path(sys.executable).with_name("ray")
    return str(exe) if exe.exists() else "ray"


def run(*args, timeout=180):
    r = subprocess.run([ray_cli(), *args], capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        raise RuntimeError(f"ray {' '.join(args)} failed ({r.returncode}): {r.stderr[-2000:]}")
    return r.stdout


def add_node(address: str) -> None:
    """One more node of one CPU."""
    run(
        "start", "--address", address, "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
        "--disable-usage-stats", "--object-store-memory", OBJECT_STORE,
    )


def wait_for_nodes(ray, n: int, timeout: float = 60) -> None:
    deadline = time.time() + timeout
    while len([x for x in ray.nodes() if x["Alive"]]) < n:
        if time.time() > deadline:
            raise RuntimeError(f"{n} nodes did not join: {ray.nodes()}")
        time.sleep(0.5)


@contextlib.contextmanager
def cluster(ray, nodes: int = 2):
    """A head node and `nodes - 1` more, one CPU each, on 127.0.0.1, the
    driver connected (RAY_ADDRESS set for the code under test); yields the
    address. Everything is stopped at the end, also on failure."""
    # A short root: Ray's socket paths must fit the 107 bytes of AF_UNIX.
    temp = tempfile.mkdtemp(prefix="cnmpray", dir="/tmp")
    port = free_port()
    address = f"127.0.0.1:{port}"
    before = os.environ.get("RAY_ADDRESS")
    try:
        run("get-auth-token", "--generate")
        run(
            "start", "--head", "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
            "--port", str(port), "--temp-dir", temp, "--dashboard-host", "127.0.0.1",
            "--dashboard-port", str(free_port()), "--disable-usage-stats",
            "--object-store-memory", OBJECT_STORE,
        )
        for _ in range(nodes - 1):
            add_node(address)
        os.environ["RAY_ADDRESS"] = address
        ray.init(address=address, log_to_driver=False)
        wait_for_nodes(ray, nodes)
        yield address
    finally:
        try:
            ray.shutdown()
        finally:
            subprocess.run([ray_cli(), "stop", "--force"], capture_output=True, timeout=120)
            if before is None:
                os.environ.pop("RAY_ADDRESS", None)
            else:
                os.environ["RAY_ADDRESS"] = before
            shutil.rmtree(temp, ignore_errors=True)
