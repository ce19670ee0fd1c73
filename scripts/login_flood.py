#!/usr/bin/env python3
"""Floods the sign-in form with unique 60 kB user names and prints the server's resident memory
(VmRSS from /proc/PID/status) before and after: the login limiter must stay bounded.

    cargo build --release
    python3 scripts/login_flood.py [--binary target/release/uframe] [--requests 12145]

Starts `uframe serve` on a free port with a fresh database in a temporary directory, sends the
requests from many loopback source addresses (127.0.x.y, so the per-address limit does not
refuse them all before the per-name table fills), then stops the server with SIGTERM.
Standard library only.
"""

import argparse
import concurrent.futures
import http.client
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.parse

NAME_BYTES = 60 * 1024


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def start(binary, directory):
    env = dict(os.environ, UFRAME_ADMIN_PASSWORD="flood-test-password", NO_COLOR="1",
               RUST_LOG="uframe=info")
    server = subprocess.Popen(
        [binary, "serve", "--bind", "127.0.0.1:0", "--database",
         os.path.join(directory, "uframe.db")],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True)
    for line in server.stdout:
        found = re.search(r"uframe listening.*127\.0\.0\.1:(\d+)", line)
        if found:
            return server, int(found.group(1))
    raise RuntimeError("the server did not start")


def login_form(port):
    """One form token and its cookie: the double-submit pair stays valid for every post."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    connection.request("GET", "/login")
    response = connection.getresponse()
    page = response.read().decode()
    cookie = response.getheader("set-cookie").split(";")[0]
    token = re.search(r'name="login_token" value="([^"]+)"', page).group(1)
    return cookie, token


def attempt(port, cookie, token, n, addresses):
    address = n % addresses
    source = f"127.0.{1 + address // 250}.{1 + address % 250}"
    name = f"{n}-" + "x" * NAME_BYTES
    body = urllib.parse.urlencode({"login_token": token, "name": name, "secret": "guess"})
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60,
                                            source_address=(source, 0))
    connection.request("POST", "/login", body, {
        "Content-Type": "application/x-www-form-urlencoded", "Cookie": cookie})
    response = connection.getresponse()
    response.read()
    connection.close()
    return response.status


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default="target/release/uframe")
    parser.add_argument("--requests", type=int, default=12145)
    parser.add_argument("--addresses", type=int, default=2000)
    parser.add_argument("--concurrency", type=int, default=8)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        server, port = start(args.binary, directory)
        try:
            cookie, token = login_form(port)
            before = rss_kib(server.pid)
            started = time.monotonic()
            statuses = {}
            with concurrent.futures.ThreadPoolExecutor(args.concurrency) as pool:
                jobs = [pool.submit(attempt, port, cookie, token, n, args.addresses)
                        for n in range(args.requests)]
                for job in concurrent.futures.as_completed(jobs):
                    status = job.result()
                    statuses[status] = statuses.get(status, 0) + 1
            took = time.monotonic() - started
            after = rss_kib(server.pid)
            print(f"{args.requests} sign-ins with unique {NAME_BYTES // 1024} kB names from "
                  f"{args.addresses} addresses in {took:.1f} s; answers {statuses}")
            print(f"server VmRSS before {before / 1024:.1f} MiB, after {after / 1024:.1f} MiB")
        finally:
            server.terminate()
            server.wait(timeout=30)


if __name__ == "__main__":
    sys.exit(main())
