"""Serve the explorer: ``tapcolumn-explorer`` (or ``python -m app.launch``) runs
``panel serve`` on the installed ``app/explorer.py``, bound to 127.0.0.1 unless ``--lan`` opens it
to a classroom network.  It works from any directory."""

from __future__ import annotations

import argparse
import ipaddress
import os
import sys
from pathlib import Path

from .limits import Limits

EXPLORER = Path(__file__).resolve().with_name("explorer.py")
#: The folder holding the ``app`` package (and, in a checkout, ``tapcore``).
PACKAGE_ROOT = EXPLORER.parents[1]


def serve_command(argv=None) -> list[str]:
    """The ``panel serve`` command line for the launcher's arguments."""
    ap = argparse.ArgumentParser(prog="tapcolumn-explorer", description=main.__doc__)
    ap.add_argument("--port", type=int, default=5006)
    ap.add_argument("--lan", metavar="HOST",
                    help="serve a classroom network: listen on every interface and accept "
                         "pages loaded from http://HOST:PORT (HOST: this machine's LAN address "
                         "or name)")
    ap.add_argument("--max-sphere-taps", type=int)
    ap.add_argument("--max-taps", type=int)
    ap.add_argument("--max-sphere-steps", type=float)
    ap.add_argument("--workers", type=int, help="compute slots (default: the machine's cores)")
    ap.add_argument("--stats", action="store_true", help="serve /tapcolumn-stats (leak checks)")
    args = ap.parse_args(argv)
    origins = [f"127.0.0.1:{args.port}", f"localhost:{args.port}"]
    address = "127.0.0.1"
    if args.lan:
        ip = _as_ip(args.lan)
        if ip is not None and ip.is_loopback:
            raise SystemExit("--lan wants this machine's network address, not 127.0.0.1")
        address, origins = "0.0.0.0", [*origins, f"{args.lan}:{args.port}"]
    cmd = [sys.executable, "-m", "panel", "serve", str(EXPLORER), "--address", address,
           "--port", str(args.port), "--num-procs", "1"]
    for origin in origins:
        cmd += ["--allow-websocket-origin", origin]
    if args.stats:
        cmd += ["--plugins", "app.stats"]
    extra = [f"--{k.replace('_', '-')}={v}" for k in ("max_sphere_taps", "max_taps",
                                                       "max_sphere_steps")
             if (v := getattr(args, k)) is not None]
    if extra:
        Limits.parse(extra)  # refuse bad limits before the server starts
        cmd += ["--args", *extra]
    if args.workers is not None and args.workers < 1:
        raise SystemExit(f"--workers = {args.workers} is outside the allowed range [1, inf)")
    return cmd


def serve_env(argv=None) -> dict:
    """The server's environment: the package importable (``--plugins app.stats``), workers."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(PACKAGE_ROOT),
                                                      env.get("PYTHONPATH")]))
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--workers", type=int)
    workers = ap.parse_known_args(argv)[0].workers
    if workers is not None:
        env["TAPCOLUMN_WORKERS"] = str(workers)
    return env


def _as_ip(host: str):
    try:
        return ipaddress.ip_address(host)
    except ValueError:
        return None  # a host name


def main(argv=None) -> None:
    """Serve the explorer: on 127.0.0.1 by default, on a classroom network with ``--lan``."""
    cmd = serve_command(argv)
    print(" ".join(cmd), flush=True)
    os.execve(cmd[0], cmd, serve_env(argv))


if __name__ == "__main__":
    main()
