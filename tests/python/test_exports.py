"""What other programs make of a fresh wavetank log and its exports, read with their own code:

- `wavetank-analyze export vtk`: every `.vtp` that the `.pvd` lists is opened with Kitware's
  XML PolyData reader (the `vtk` wheel, the reader ParaView uses) at the log's snapshot time;
  point and vertex counts, and every point's pressure and id, equal the log's `/particles`.
- A log re-written by the official Python `mcap` writer with lz4 chunks reads in
  `wavetank-analyze` and reports exactly what the zstd original reports (`report --json`).
- The reading part of docs/python.md's example runs against the fresh log.
- A killed run's log (no summary, no footer) exports up to its last complete chunk, with a
  warning and exit 0.
- The Foxglove layout (tools/foxglove/wavetank-layout.json) is JSON and names only topics the
  log has.

    python tests/python/test_exports.py     # needs `pip install mcap lz4 vtk`

Runs target/release/wavetank and wavetank-analyze (WAVETANK_BIN to use another build).
"""

import base64
import json
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("WAVETANK_BIN", ROOT / "target" / "release" / "wavetank"))
ANALYZE = BIN.parent / "wavetank-analyze"

# The tests' tiny tank for 1 s with 4 snapshots a second (five /particles snapshots), with the
# quickstart's gauges, which the Foxglove layout and docs/python.md name.
CASE = json.loads((ROOT / "tests" / "cases" / "tiny.json").read_text())
CASE.update(name="pytest_exports", duration=1.0)
CASE["output"]["snapshot_rate"] = 4.0
CASE["gauges"] = json.loads((ROOT / "cases" / "quickstart.json").read_text())["gauges"]


def skip(why):
    """Skip a part that cannot run here, or fail under WAVETANK_REQUIRE_ALL=1 (CI sets it)."""
    if os.environ.get("WAVETANK_REQUIRE_ALL") == "1":
        raise AssertionError(f"{why}, and WAVETANK_REQUIRE_ALL=1 forbids skipping it")
    raise unittest.SkipTest(why)


def snapshots(path):
    """The log's /particles clouds in time order: (log_time ns, decoded JSON)."""
    with open(path, "rb") as f:
        return [
            (m.log_time, json.loads(m.data))
            for _, _, m in make_reader(f).iter_messages(topics=["/particles"])
        ]


def field_values(cloud, name):
    """One field of every point of a foxglove.PointCloud, unpacked by its offset and type."""
    raw = base64.b64decode(cloud["data"])
    stride = cloud["point_stride"]
    f = next(f for f in cloud["fields"] if f["name"] == name)
    fmt = {1: "<B", 5: "<I", 7: "<f"}[f["type"]]
    return [struct.unpack_from(fmt, raw, i + f["offset"])[0] for i in range(0, len(raw), stride)]


def analyze(*args):
    return subprocess.run([str(ANALYZE), *map(str, args)], capture_output=True, text=True, timeout=300)


class ExportsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for b in (BIN, ANALYZE):
            if not b.is_file():
                skip(f"{b} not built (cargo build --release)")
        cls.tmp = tempfile.TemporaryDirectory(prefix="wavetank-exports-")
        cls.dir = Path(cls.tmp.name)
        case = cls.dir / "case.json"
        case.write_text(json.dumps(CASE))
        cls.log = cls.dir / "run.mcap"
        r = subprocess.run(
            [str(BIN), "run", str(case), "--out", str(cls.log), "--quiet"],
            capture_output=True, text=True, timeout=600,
        )
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_vtk_export_opens_in_kitwares_reader(self):
        try:
            import vtk
        except ImportError:
            skip("the vtk wheel is not installed (pip install vtk)")
        out = self.dir / "vtk"
        r = analyze("export", "vtk", self.log, out)
        self.assertEqual(r.returncode, 0, r.stderr)
        clouds = snapshots(self.log)
        self.assertEqual(len(clouds), 5)
        datasets = ET.parse(out / "run.pvd").getroot().find("Collection").findall("DataSet")
        self.assertEqual(len(datasets), len(clouds))
        for ds, (log_time, cloud) in zip(datasets, clouds):
            self.assertEqual(float(ds.get("timestep")), log_time / 1e9)
            reader = vtk.vtkXMLPolyDataReader()
            reader.SetFileName(str(out / ds.get("file")))
            reader.Update()
            self.assertEqual(reader.GetErrorCode(), 0, ds.get("file"))
            poly = reader.GetOutput()
            n = len(base64.b64decode(cloud["data"])) // cloud["point_stride"]
            self.assertEqual(poly.GetNumberOfPoints(), n)
            self.assertEqual(poly.GetNumberOfVerts(), n)
            data = poly.GetPointData()
            self.assertEqual(data.GetScalars().GetName(), "p")
            for name in ("vx", "vy", "p", "rho", "id", "kind"):
                self.assertIsNotNone(data.GetArray(name), name)
            p = data.GetArray("p")
            ids = data.GetArray("id")
            self.assertEqual([p.GetValue(i) for i in range(n)], field_values(cloud, "p"))
            self.assertEqual([ids.GetValue(i) for i in range(n)], field_values(cloud, "id"))
            xs = field_values(cloud, "x")
            self.assertEqual(poly.GetPoint(n // 2)[0], xs[n // 2])
        print(f"\nvtk {vtk.vtkVersion.GetVTKVersion()}: {len(datasets)} snapshots of {n} points read", file=sys.stderr)

    def test_exports_of_a_killed_log(self):
        case = dict(CASE, name="pytest_killed", duration=60.0)
        case["output"] = dict(CASE["output"], flush_interval=0.2)
        path = self.dir / "killed.json"
        path.write_text(json.dumps(case))
        log = self.dir / "killed.mcap"
        p = subprocess.Popen([str(BIN), "run", str(path), "--out", str(log), "--quiet", "--threads", "1"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(2.0)
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
        # What the official reader recovers in file order before the cut.
        clouds = 0
        with open(log, "rb") as f:
            try:
                for _, channel, _ in NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False):
                    clouds += channel.topic == "/particles"
            except (McapError, EOFError, ValueError):
                pass
        self.assertGreater(clouds, 0)
        for fmt in ("vtk", "csv"):
            r = analyze("export", fmt, log, self.dir / f"killed-{fmt}")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("warning: the log is truncated", r.stderr)
            self.assertIn("data reaches t =", r.stderr)
        datasets = ET.parse(self.dir / "killed-vtk" / "killed.pvd").getroot().find("Collection").findall("DataSet")
        self.assertEqual(len(datasets), clouds)
        gauges = (self.dir / "killed-csv" / "killed_gauges.csv").read_text().splitlines()
        self.assertEqual(gauges[0], "time [s],W1 x=0.5 [m],W2 x=0.75 [m],W3 x=1 [m]")
        self.assertGreater(len(gauges), 2)

    def test_lz4_rewrite_reports_the_same_numbers(self):
        lz4 = self.dir / "lz4.mcap"
        with open(self.log, "rb") as f, open(lz4, "wb") as g:
            reader = make_reader(f)
            writer = Writer(g, compression=CompressionType.LZ4, chunk_size=64 * 1024)
            writer.start(profile="", library="python mcap (test_exports.py)")
            schemas, channels = {}, {}
            for schema, channel, message in reader.iter_messages(log_time_order=False):
                if schema.id not in schemas:
                    schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
                if channel.id not in channels:
                    channels[channel.id] = writer.register_channel(
                        channel.topic, channel.message_encoding, schemas[schema.id], channel.metadata
                    )
                writer.add_message(
                    channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence
                )
            for m in reader.iter_metadata():
                writer.add_metadata(m.name, m.metadata)
            writer.finish()
        with open(lz4, "rb") as f:
            compressions = {r.compression for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)}
        self.assertEqual(compressions, {"lz4"})
        a, b = analyze("report", self.log, "--json"), analyze("report", lz4, "--json")
        self.assertEqual(b.returncode, a.returncode, b.stderr)
        ra, rb = json.loads(a.stdout), json.loads(b.stdout)
        # The report names the file it read; everything else must be the same.
        self.assertEqual((ra.pop("file"), rb.pop("file")), (str(self.log), str(lz4)))
        self.assertTrue(any(g.get("height") is not None or g.get("reason") for g in ra["gauges"]))
        self.assertEqual(ra, rb)

    def test_python_doc_example_reads_a_fresh_log(self):
        text = (ROOT / "docs" / "python.md").read_text()
        blocks = re.findall(r"```python\n(.*?)```", text, re.S)
        self.assertGreaterEqual(len(blocks), 2, "docs/python.md: a reading and a plotting block")
        reading = blocks[0]
        self.assertIn('LOG = "runs/quickstart.mcap"', reading)
        scope = {}
        exec(compile(reading.replace('"runs/quickstart.mcap"', repr(str(self.log))), "docs/python.md", "exec"), scope)
        with open(self.log, "rb") as f:
            n = sum(1 for _ in make_reader(f).iter_messages(topics=["/gauges/W1"]))
        self.assertEqual(len(scope["t"]), n)
        self.assertEqual(len(scope["eta"]), n)
        self.assertEqual(scope["x"], 0.5)
        self.assertEqual(scope["t"][-1], 1.0)

    def test_foxglove_layout_names_only_topics_of_a_real_log(self):
        layout = json.loads((ROOT / "tools" / "foxglove" / "wavetank-layout.json").read_text())
        with open(self.log, "rb") as f:
            topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
        named = set()

        def walk(v):
            if isinstance(v, dict):
                for k, x in v.items():
                    if k in ("topic", "topicName") and isinstance(x, str):
                        named.add(x)
                    walk(x)
            elif isinstance(v, list):
                for x in v:
                    walk(x)
            elif isinstance(v, str):
                # Plot paths (`/gauges/W1.eta`) and 3D topic keys (`topics./particles`).
                m = re.match(r"^(/[A-Za-z0-9_/]+)(\.|$)", v)
                if m:
                    named.add(m.group(1))

        walk(layout["configById"])
        for k in layout["configById"].values():
            for t in k.get("topics", {}):
                named.add(t)
        named.discard("/")
        self.assertTrue(named, "the layout names no topic")
        self.assertTrue({"/particles", "/events", "/flap"} <= named, named)
        self.assertFalse(named - topics, f"the layout names topics the log lacks: {named - topics}")


if __name__ == "__main__":
    unittest.main(verbosity=2)
