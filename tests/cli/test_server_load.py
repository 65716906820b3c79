"""Many clients at once: 16 threads submit 100 jobs in all, each of 10 distinct bakes ten
times over.  Every job must end done with the right files, each distinct bake is baked
exactly once, the rest come from the cache (or share the bake under way), and nothing is
lost.  Prints jobs per second and the latency of cache hits (a benchmark, not asserted)."""
import os
import tempfile
import threading
import time
import unittest

import gltf_writer as gw
from server_harness import Server

CLIENTS = 16
JOBS = 100


class Load(unittest.TestCase):
    def test_concurrent_clients_with_duplicates(self):
        with tempfile.TemporaryDirectory() as tmp:
            root = os.path.join(tmp, "root")
            os.makedirs(root)
            variants = []
            for i in range(5):
                pos, idx = gw.uv_sphere(0.5 + 0.1 * i, (0.0, 1.0, 0.0), nu=16, nv=8)
                gw.write(os.path.join(root, "s%d.gltf" % i),
                         gw.document([{"name": "Ball", "pos": pos, "idx": idx, "extras": {"aofield": {}}}]))
                for res in (4, 5):
                    variants.append({"scene": "s%d.gltf" % i, "res": [res, res, res], "cube": 8})
            work = [variants[n % len(variants)] for n in range(JOBS)]

            with Server(os.path.join(tmp, "data"), root=root, workers=2) as srv:
                lock = threading.Lock()
                results, hit_latency, errors = [], [], []

                def client(k):
                    try:
                        for n in range(k, JOBS, CLIENTS):
                            t = time.perf_counter()
                            status, job = srv.call("POST", "/v1/bakes", work[n])
                            dt = time.perf_counter() - t
                            if status == 200:
                                with lock:
                                    hit_latency.append(dt)
                            elif status != 202:
                                raise AssertionError((status, job))
                            if job["state"] != "done":
                                job = srv.wait(job["id"], timeout=240)
                            with lock:
                                results.append((n, job))
                    except Exception as e:  # noqa: BLE001 - reported below
                        with lock:
                            errors.append(repr(e))

                start = time.perf_counter()
                threads = [threading.Thread(target=client, args=(k,)) for k in range(CLIENTS)]
                for t in threads:
                    t.start()
                for t in threads:
                    t.join(timeout=600)
                wall = time.perf_counter() - start
                self.assertEqual(errors, [], srv.log())
                self.assertEqual(len(results), JOBS)

                by_variant = {}
                for n, job in results:
                    self.assertEqual(job["state"], "done", job)
                    files = {f["name"]: f["sha256"] for f in job["files"] if f["name"] != "manifest.json"}
                    self.assertEqual(set(files), {"Ball.aofield", "Ball.aofield.exr"})
                    by_variant.setdefault(n % len(variants), set()).add(tuple(sorted(files.items())))
                for v, outputs in by_variant.items():
                    self.assertEqual(len(outputs), 1, "variant %d gave different files" % v)

                status, listing = srv.call("GET", "/v1/bakes?limit=1000")
                self.assertEqual(status, 200)
                ids = {j["id"] for j in listing["jobs"]}
                self.assertEqual(ids, {job["id"] for _, job in results})  # nothing lost, nothing extra

                m = srv.metrics()
                self.assertEqual(m['aofield_bakes_total{result="done"}'], len(variants))  # each baked once
                self.assertEqual(m['aofield_jobs{state="done"}'], JOBS)
                self.assertEqual(m["aofield_cache_hits_total"] + m["aofield_cache_misses_total"], JOBS)

                hit_latency.sort()
                pct = lambda p: hit_latency[min(len(hit_latency) - 1, int(p * len(hit_latency)))] * 1000
                print("\nload: %d jobs from %d clients in %.2f s = %.1f jobs/s; %d cache hits answered 200, "
                      "latency p50 %.1f ms, p99 %.1f ms; %d bakes shared by concurrent duplicates"
                      % (JOBS, CLIENTS, wall, JOBS / wall, len(hit_latency), pct(0.50) if hit_latency else 0,
                         pct(0.99) if hit_latency else 0, m["aofield_bakes_shared_total"]))


if __name__ == "__main__":
    unittest.main()
