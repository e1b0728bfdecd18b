"""scripts/cpu_hours.py on a store and run folders made here: each trained epoch's seconds once (a resumed
epoch's last line), PreSegNet epochs reused from another run not at all, times the run's threads; runs not
done and runs of other sweeps left out; a missing folder named; an unknown sweep one error line, exit 1."""
import json
import os
import sqlite3
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "cpu_hours.py")


class CpuHours(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        d = self.tmp.name
        self.db = os.path.join(d, "r.sqlite")
        self.runs = os.path.join(d, "runs")
        c = sqlite3.connect(self.db)
        c.executescript("CREATE TABLE sweeps (name TEXT PRIMARY KEY); CREATE TABLE runs (run_id TEXT, state TEXT);"
                        "CREATE TABLE sweep_runs (sweep TEXT, run_id TEXT);")
        c.executemany("INSERT INTO sweeps VALUES (?)", [("s",), ("t",)])
        for rid, state, sweep in [("a", "done", "s"), ("b", "done", "s"), ("c", "pending", "s"), ("d", "done", "t"), ("e", "done", "s")]:
            c.execute("INSERT INTO runs VALUES (?, ?)", (rid, state))
            c.execute("INSERT INTO sweep_runs VALUES (?, ?)", (sweep, rid))
        c.commit()
        c.close()
        self.folder("a", 2, [{"stage": "presegnet", "epoch": 1, "seconds": 100}, {"stage": "motion", "epoch": 1, "seconds": 50},
                             {"stage": "motion", "epoch": 2, "seconds": 30}, {"stage": "motion", "epoch": 2, "seconds": 40}])
        self.folder("b", 1, [{"stage": "presegnet", "epoch": 1, "seconds": 100, "reused_from": "a"},
                             {"stage": "motion", "epoch": 1, "seconds": 360}])
        self.folder("c", 1, [{"stage": "motion", "epoch": 1, "seconds": 9999}])
        self.folder("d", 1, [{"stage": "motion", "epoch": 1, "seconds": 9999}])

    def folder(self, rid, threads, epochs):
        f = os.path.join(self.runs, rid)
        os.makedirs(f)
        with open(os.path.join(f, "config.json"), "w") as o:
            json.dump({"full": {"runtime": {"threads": threads}}}, o)
        with open(os.path.join(f, "train.jsonl"), "w") as o:
            for e in epochs:
                o.write(json.dumps(e) + "\n")

    def run_script(self, *sweeps):
        return subprocess.run([sys.executable, SCRIPT, *sweeps, "--db", self.db, "--runs", self.runs],
                              capture_output=True, text=True)

    def test_counts_each_trained_epoch_once_times_threads(self):
        r = self.run_script("s")
        self.assertEqual(r.returncode, 0, r.stderr)
        # a: (100 + 50 + 40) x 2 threads = 380 s; b: 360 s (its PreSegNet reused); e: no folder.
        self.assertEqual(r.stdout, "s: %.2f CPU h training over 2 done runs (1 without a folder: e)\n" % (740 / 3600))

    def test_unknown_sweep(self):
        r = self.run_script("nope")
        self.assertEqual(r.returncode, 1)
        self.assertEqual(r.stderr.count("\n"), 1)
        self.assertIn("no sweep named nope", r.stderr)


if __name__ == "__main__":
    unittest.main()
