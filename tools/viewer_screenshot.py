"""A screenshot of an l2e log opened in Lichtblick (the open-source Foxglove Studio) in headless Chromium.

    python tools/viewer_screenshot.py LICHTBLICK_WEB_DIR LOG.mcap OUT.png [--at-s 60]

LICHTBLICK_WEB_DIR is Lichtblick's web build (`yarn install && yarn web:build:prod` in a clone of
lichtblick-suite/lichtblick gives web/.webpack). The script serves the build and the log on
127.0.0.1 (with HTTP range requests, which Lichtblick's remote-file source reads with), injects a
layout (a 3D panel that shows /map, /scene and /robot/pose and follows base_link, and a plot of
explored area), opens `?ds=remote-file&ds.url=...&time=...` in the system's Chromium (headless,
driven by puppeteer-core from tools/viewer) and writes the screenshot. Used for the picture in docs/distributed.md; nothing in the tests needs it.
"""

from __future__ import annotations

import argparse
import datetime as dt
import functools
import http.server
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

LAYOUT = {
    "configById": {
        "3D!map": {
            "followTf": "base_link",
            "followMode": "follow-position",
            "cameraState": {"distance": 14, "perspective": False, "phi": 0, "thetaOffset": 90,
                            "targetOffset": [0, 0, 0], "target": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                            "fovy": 45, "near": 0.5, "far": 5000},  # fmt: skip
            "topics": {"/map": {"visible": True, "colorMode": "gradient", "minValue": -1, "maxValue": 100},
                       "/scene": {"visible": True}, "/robot/pose": {"visible": True, "type": "arrow"}},  # fmt: skip
            "transforms": {"frame:base_link": {"visible": True}},
            "layers": {},
        },
        "Plot!area": {"paths": [{"value": "/actor/step.explored_m2", "enabled": True}], "title": "explored m2"},
    },
    "globalVariables": {},
    "userNodes": {},
    "playbackConfig": {"speed": 1.0},
    "layout": {"first": "3D!map", "second": "Plot!area", "direction": "row", "splitPercentage": 70},
}


class RangeHandler(http.server.SimpleHTTPRequestHandler):
    """Static files with single byte-range requests (the remote-file source reads in ranges)."""

    def end_headers(self) -> None:
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        spec = self.headers.get("Range")
        path = Path(self.translate_path(self.path))
        if not spec or not path.is_file():
            return super().do_GET()
        size = path.stat().st_size
        first, _, last = spec.removeprefix("bytes=").partition("-")
        start, end = int(first or 0), min(int(last) if last else size - 1, size - 1)
        self.send_response(206)
        self.send_header("Content-Type", "application/octet-stream")
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(end - start + 1))
        self.end_headers()
        with path.open("rb") as handle:
            handle.seek(start)
            self.wfile.write(handle.read(end - start + 1))

    def log_message(self, format, *args) -> None:  # noqa: A002 (http.server's name)
        if os.environ.get("SHOT_DEBUG"):
            sys.stderr.write(f"http: {format % args}\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("web_dir", type=Path)
    parser.add_argument("log", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--at-s", type=float, default=None, help="seconds into the log to show (default: its end)")
    parser.add_argument("--port", type=int, default=8765)
    parser.add_argument("--wait-s", type=float, default=25.0, help="seconds the page gets to load and draw")
    args = parser.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None or not (args.web_dir / "index.html").is_file():
        print("needs chromium on PATH and a Lichtblick web build (index.html) in WEB_DIR", file=sys.stderr)
        return 2
    sys.path.insert(0, str(Path(__file__).parents[1]))
    from l2e.common.mcaplog import read_messages

    first_ns, last_ns = read_messages(args.log, topics=set()).time_span_ns
    at_ns = last_ns - 1_000_000 if args.at_s is None else first_ns + int(args.at_s * 1e9)
    at = dt.datetime.fromtimestamp(at_ns / 1e9, tz=dt.UTC).isoformat().replace("+00:00", "Z")
    with tempfile.TemporaryDirectory() as folder:
        site = Path(folder) / "site"
        shutil.copytree(args.web_dir, site)
        shutil.copy(args.log, site / "log.mcap")
        index = site / "index.html"
        # the placeholder Lichtblick's Docker image fills with a default layout
        placeholder = "/*LICHTBLICK_SUITE_DEFAULT_LAYOUT_PLACEHOLDER*/"
        html = index.read_text()
        if placeholder not in html:
            print("the web build has no default-layout placeholder: the layout is left as it is", file=sys.stderr)
        index.write_text(html.replace(placeholder, json.dumps(LAYOUT), 1))
        handler = functools.partial(RangeHandler, directory=str(site))
        server = http.server.ThreadingHTTPServer(("127.0.0.1", args.port), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        base = f"http://127.0.0.1:{args.port}"
        url = f"{base}/?ds=remote-file&ds.url={base}/log.mcap&time={at}"
        driver = Path(__file__).parent / "viewer"
        if not (driver / "node_modules").is_dir():
            subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=driver, check=True, timeout=300)
        command = ["node", str(driver / "shot.mjs"), chromium, url, str(args.out.resolve()), str(args.wait_s)]
        try:
            subprocess.run(command, check=True, timeout=300, env={**os.environ, "HOME": folder})
        finally:
            server.shutdown()
    print(f"wrote {args.out} ({url})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
