#!/usr/bin/env python3
"""Seeds tests/fuzz/corpus/: gathers candidate inputs per fuzz target from the project's
files (dbc/*.dbc, vehicle_model/scenarios/*.json, firmware/configs/*.json, tests/fuzz/seeds)
and ../shared/data where present (DBCs, libpanda drive logs), cut to small pieces, and
writes them to OUT/<target>/ (default build-fuzz/seeds). Then minimise each into the
committed corpus with libFuzzer:

  tests/fuzz/seed_corpus.py && for t in ...; do
    build-fuzz/bin/fuzz_$t -merge=1 tests/fuzz/corpus/$t build-fuzz/seeds/$t; done

(SAIL_FUZZ_MERGE=1 tools/sail fuzz then merges what each run finds.)
usage: seed_corpus.py [OUT]"""
import glob
import os
import sys

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
shared = os.path.join(os.path.dirname(root), "shared", "data")
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "build-fuzz", "seeds")
CHUNK = 2048  # bytes per piece of a large file, cut at line ends


def put(target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def pieces(data, limit=CHUNK, max_pieces=64):
    """A file's head, then more line-aligned pieces spread over it."""
    lines = data.splitlines(keepends=True)
    chunks, cur = [], b""
    for line in lines:
        if cur and len(cur) + len(line) > limit:
            chunks.append(cur)
            cur = b""
        cur += line[:limit]
    if cur:
        chunks.append(cur)
    step = max(1, len(chunks) // max_pieces)
    return chunks[::step][:max_pieces]


def files(target, paths, limit=CHUNK, max_pieces=64):
    for p in paths:
        with open(p, "rb") as f:
            data = f.read()
        base = os.path.basename(p)
        for i, c in enumerate(pieces(data, limit, max_pieces)):
            # A whole small file of ../shared/data is not copied into the project: tools/sail
            # fuzz reads ../shared/data itself as a further seed folder.
            if c == data and p.startswith(shared):
                continue
            put(target, f"{base}.{i}", c)


def nmea(body):
    x = 0
    for ch in body:
        x ^= ord(ch)
    return "$%s*%02X\r\n" % (body, x)


files("dbc", glob.glob(f"{root}/dbc/*.dbc") + glob.glob(f"{shared}/dbc/**/*.dbc", recursive=True)
      + glob.glob(f"{shared}/dbc/**/*.DBC", recursive=True), max_pieces=8)
seeds = f"{root}/tests/fuzz/seeds"
files("candump", [f"{seeds}/sample.log"])
files("asc", [f"{seeds}/sample.asc"])
files("libpanda", [f"{seeds}/sample.csv"] + glob.glob(f"{shared}/drives/*libpanda*.csv"), max_pieces=16)
files("cannelloni", [f"{seeds}/cannelloni.bin"])
# The same drives as candump and ASC, when a sail-can is at hand (SAIL_CAN=path).
sail_can = os.environ.get("SAIL_CAN")
if sail_can:
    import subprocess
    for p in glob.glob(f"{shared}/drives/*libpanda*.csv"):
        for fmt, ext in (("candump", "log"), ("asc", "asc")):
            dst = os.path.join(out, f"drive.{ext}")
            subprocess.run([sail_can, "convert", p, dst], check=True)
            files(fmt, [dst], max_pieces=16)
            os.remove(dst)
files("scenario", glob.glob(f"{root}/vehicle_model/scenarios/*.json"), limit=1 << 20)
files("firmware_config", glob.glob(f"{root}/firmware/configs/*.json"), limit=1 << 20)
put("firmware_config", "ramp.json", '{"ramp": {"up_rate_mps2": 1.0, "down_rate_mps2": 1.5, "output_period_s": 0}, '
    '"limits": {"u_min_mps2": -3.0, "u_max_mps2": 1.5, "jerk_max_mps3": null}, "gps2vsl": {"directions": ["w"]}}')

for name, s in {
    "rmc": nmea("GPRMC,120000.00,A,3603.0741,N,08641.8352,W,48.60,270.00,121226,,,A"),
    "rmc_v": nmea("GPRMC,120000.00,V,,,,,,,121226,,,N"),
    "gga": nmea("GPGGA,120000.00,3603.0741,N,08641.8352,W,1,10,0.9,180.0,M,-30.0,M,,"),
    "gga_0": nmea("GPGGA,120000.00,,,,,0,00,99.9,,M,,M,,"),
    "gsv": nmea("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00"),
    "bad": "$GPRMC,120000.00,A,3603.0741,N,08641.8352,W,48.60,270.00,121226,,,A*00\r\n",
}.items():
    put("nmea", name, s)

put("vsl_snapshot", "project.json", '{"generated_at": "2026-12-12T06:00:00Z", "window_s": 86400, "gantries": ['
    '{"id": 41, "direction": "w", "mile_marker": 53.19, "lat": 36.1161374, "lon": -86.7252193, "default_mph": 70, '
    '"posted_mph": 45, "triggered": true, "posted_at": "2026-12-12T05:59:00Z"}, {"id": 42, "direction": "w", '
    '"mile_marker": 53.6, "lat": 36.12, "lon": -86.73, "default_mph": 70, "posted_mph": null, "triggered": false, '
    '"posted_at": null}]}')
put("vsl_snapshot", "rows.json", '[["I-24", "w", 41, 53.19, 36.1161374, -86.7252193, 70, true, "2026-12-12T05:59:00Z", 45], '
    '["I-24", "w", 42, 53.6, 36.12, -86.73, 70, false, null, "70"], ["I-24", "e", 43, 54.0, 36.1, -86.7, 70, false, null, 200]]')
put("vsl_snapshot", "rejects.json", '{"gantries": [{"id": 52, "posted_mph": 0, "default_mph": 70}, '
    '{"id": 52, "posted_mph": 50, "default_mph": 70}, {"id": "x"}]}')

put("postings", "one.json", '{"gantry": 65, "mph": 45}')
put("postings", "list.json", '[{"gantry": 65, "mph": 45, "source": "toc", "operator": "jo"}, {"gantry": 66, "mph": 50.5}]')
put("postings", "bad.json", '{"gantry": 65, "mph": 1e400, "speed": 3}')

for i, q in enumerate(["direction=w", "direction=e&mm_min=55&mm_max=60", "mm_min=60&mm_max=55", "mm_max=inf",
                       "foo=1", "mm_min=5.5e1&direction=w"]):
    put("vsl_query", f"q{i}", q)

# fuzz_firmware_core programs (opcodes: fuzz_firmware_core.cpp). Car messages by index:
# 0 SPEED, 1 PCM_CRUISE, 2 PCM_CRUISE_2, 3 BRAKE_MODULE, 4 DSU_CRUISE, 5 TRACK_A_0.
def car(msg, *signal_bytes):
    return bytes([0, msg, *signal_bytes])


def program(config, mm_hi, speed_b, with_lead, posted):
    p = bytes([config])
    p += car(0, 0, speed_b, 0)                       # SPEED (encoder, speed, checksum)
    p += car(1, 255, 255, 0, 128, 136, 0)            # PCM_CRUISE: gas released, active, state 8
    p += car(2, 0, 255, 110, 0, 0)                   # PCM_CRUISE_2: main on, set 110 km/h
    p += car(3, 0)                                   # BRAKE_MODULE: not pressed
    p += car(4, 0, 255, 60 if with_lead else 255, 0, 0, 0, 0, 0)  # DSU_CRUISE
    p += bytes([4, mm_hi, 0, speed_b // 2, 192, 1])  # GPS: RMC on the centre line, westbound
    p += bytes([5, 63]) * 3
    p += bytes([7, 3, 0, posted, 1, posted, 2, posted, 0, 0])  # a snapshot answer
    p += bytes([5, 63]) * 4
    p += bytes([7, 3, 0, posted + 20, 1, posted + 20, 2, posted + 20, 0, 0])
    p += bytes([5, 63]) * 4
    p += car(1, 0, 0, 0, 128, 0, 0) + bytes([5, 20])  # disengage
    return p


for i, (cfg, mm, v, lead, posted) in enumerate([(0, 200, 92, False, 45), (1, 120, 80, True, 30), (2, 40, 100, False, 70),
                                                 (3, 250, 60, True, 55)]):
    put("firmware_core", f"drive{i}", program(cfg, mm, v, lead, posted))
