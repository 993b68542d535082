"""Independent reader test: an interrupted and a killed wavetank log read with the
official Python `mcap` package, every message validated with `jsonschema` against schemas/.

Runs target/release/wavetank itself (set WAVETANK_BIN to use another build) on a tiny case:
SIGINT after 1 s (a finished log, status interrupted) and SIGKILL after 1.5 s (no summary, no
footer: read with the non-indexed streaming reader up to its last complete record).

    python tests/python/test_logs.py        # needs `pip install mcap jsonschema`
"""

import base64
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

import jsonschema
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, SeekingReader

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("WAVETANK_BIN", ROOT / "target" / "release" / "wavetank"))
ANALYZE = BIN.parent / "wavetank-analyze"
FLUSH = 0.2

# The tests' tiny tank, long enough to be stopped mid-run, flushed often.
CASE = json.loads((ROOT / "tests" / "cases" / "tiny.json").read_text())
CASE.update(name="pytest_faults", duration=60.0)
CASE["output"]["flush_interval"] = FLUSH

SAMPLED = ["/gauges/G1", "/gauges/G2", "/surface", "/energy", "/flap", "/solver", "/particles"]


def load_schemas():
    """Every schema file of schemas/, by its title (the MCAP schema name)."""
    out = {}
    for p in sorted((ROOT / "schemas").glob("*.schema.json")):
        text = p.read_text()
        schema = json.loads(text)
        jsonschema.Draft202012Validator.check_schema(schema)
        out[schema["title"]] = (text, jsonschema.Draft202012Validator(schema))
    return out


SCHEMAS = load_schemas()


def nanos(t):
    return round(t * 1e9)


class Collected:
    def __init__(self):
        self.by_topic = {}
        self.metadata = []
        self.count = 0


def check_message(test, schema, channel, message, out):
    """Validate one message against the repository's schema file and collect it."""
    test.assertIn(schema.name, SCHEMAS, f"unknown schema {schema.name}")
    text, validator = SCHEMAS[schema.name]
    test.assertEqual(schema.encoding, "jsonschema")
    test.assertEqual(json.loads(schema.data), json.loads(text), f"{schema.name} differs from schemas/")
    test.assertEqual(channel.message_encoding, "json")
    d = json.loads(message.data)
    errors = sorted(validator.iter_errors(d), key=str)
    test.assertFalse(errors, f"{channel.topic} at {message.log_time}: {errors[:1]}")
    test.assertEqual(message.log_time, message.publish_time)
    if schema.name == "foxglove.PointCloud":
        raw = base64.b64decode(d["data"])
        test.assertEqual(len(raw) % d["point_stride"], 0)
        test.assertGreater(len(raw), 0)
    out.by_topic.setdefault(channel.topic, []).append((message.log_time, d))
    out.count += 1


def spawn(case_path, out):
    return subprocess.Popen(
        [str(BIN), "run", str(case_path), "--out", str(out), "--quiet", "--threads", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def skip(why):
    """Skip a part that cannot run here, or fail under WAVETANK_REQUIRE_ALL=1 (CI sets it so
    that it can never pass by skipping)."""
    if os.environ.get("WAVETANK_REQUIRE_ALL") == "1":
        raise AssertionError(f"{why}, and WAVETANK_REQUIRE_ALL=1 forbids skipping it")
    raise unittest.SkipTest(why)


class LogsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not BIN.is_file():
            skip(f"{BIN} not built (cargo build --release)")
        cls.tmp = tempfile.TemporaryDirectory(prefix="wavetank-pytest-")
        cls.dir = Path(cls.tmp.name)
        cls.case = cls.dir / "case.json"
        cls.case.write_text(json.dumps(CASE))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_interrupted_log(self):
        out = self.dir / "interrupted.mcap"
        p = spawn(self.case, out)
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 130, err.decode())
        got = Collected()
        with open(out, "rb") as f:
            reader = SeekingReader(f, validate_crcs=True)
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                check_message(self, schema, channel, message, got)
            run = [m for m in reader.iter_metadata() if m.name == "run"][-1].metadata
            case = json.loads(next(m for m in reader.iter_metadata() if m.name == "case").metadata["json"])
        self.assertEqual(run["status"], "interrupted")
        self.assertEqual(case["output"]["flush_interval"], FLUSH)
        end = nanos(float(run["end_t"]))
        self.assertGreater(end, nanos(0.05))
        for topic in SAMPLED:
            times = [t for t, _ in got.by_topic.get(topic, [])]
            self.assertTrue(times, f"{topic} empty")
            self.assertEqual(max(times), end, f"{topic} reaches the stop")
        events = got.by_topic["/events"]
        self.assertEqual(len(events), 1)
        self.assertIn("SIGINT", events[0][1]["message"])
        self.assertEqual(max(t for ts in got.by_topic.values() for t, _ in ts), end)
        print(f"\ninterrupted: exit 130, end_t = {run['end_t']} s, {got.count} messages valid", file=sys.stderr)

    def test_killed_log(self):
        out = self.dir / "killed.mcap"
        p = spawn(self.case, out)
        time.sleep(1.5)
        p.send_signal(signal.SIGKILL)
        killed = time.time()
        p.communicate(timeout=60)
        self.assertEqual(p.returncode, -signal.SIGKILL)
        lag = killed - out.stat().st_mtime
        got = Collected()
        cut = None
        with open(out, "rb") as f:
            reader = NonSeekingReader(f, validate_crcs=True)
            try:
                # File order: the log-time-ordered read buffers to the end, which a cut file lacks.
                for schema, channel, message in reader.iter_messages(log_time_order=False):
                    check_message(self, schema, channel, message, got)
            except (McapError, EOFError, ValueError) as e:  # the file ends without a footer
                cut = e
        with open(out, "rb") as f:
            runs = []
            try:
                for m in NonSeekingReader(f).iter_metadata():
                    if m.name == "run":
                        runs.append(m.metadata)
            except (McapError, EOFError, ValueError):
                pass
        self.assertEqual(runs[-1]["status"], "running")
        self.assertGreater(got.count, 50)
        reach = max(t for ts in got.by_topic.values() for t, _ in ts)
        self.assertGreater(reach, nanos(0.1))
        for topic in ["/gauges/G1", "/energy", "/particles"]:
            self.assertIn(topic, got.by_topic)
        self.assertLess(lag, FLUSH + 0.3, f"last flush {lag:.3f} s before the kill")
        if not ANALYZE.is_file():
            skip(f"{ANALYZE} not built: its reading of the killed log did not run")
        else:
            info = subprocess.run([str(ANALYZE), "info", str(out)], capture_output=True, text=True)
            self.assertEqual(info.returncode, 0, info.stderr)
            text = info.stdout + info.stderr
            self.assertIn("truncated", text)
            said = float(text.split("data reaches t = ")[1].split(" ")[0])
            self.assertAlmostEqual(said, reach / 1e9, delta=1e-3)
        print(
            f"\nkilled: {got.count} messages valid to t = {reach / 1e9:.3f} s, last flush {lag:.3f} s "
            f"before the kill, stream ended with {type(cut).__name__ if cut else 'no error'}",
            file=sys.stderr,
        )


if __name__ == "__main__":
    unittest.main(verbosity=2)
