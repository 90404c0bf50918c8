"""clients/python/grasp_client.py against the built grasp-server, started as a user starts it.

Run by ctest: GRASP_SERVER (the binary) and GRASP_TEST_MODEL (the colour test model directory)
come from the environment; /usr/bin/python3 -m unittest discovers this file.
"""

import http.server
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "clients", "python"))

from grasp_client import GraspClient, GraspError  # noqa: E402

SERVER = os.environ.get("GRASP_SERVER", "")
MODEL = os.environ.get("GRASP_TEST_MODEL", "")


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def red_png(size=32):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    rows = b"".join(b"\x00" + b"\xff\x00\x00" * size for _ in range(size))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


@unittest.skipUnless(os.path.isfile(SERVER) and os.path.isfile(os.path.join(MODEL, "model.json")),
                     "needs GRASP_SERVER and GRASP_TEST_MODEL (the built binary and test model)")
class GraspClientAgainstTheServer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="grasp-client-")
        cls.port = free_port()
        cls.log = open(os.path.join(cls.work, "server.log"), "wb")
        cls.server = subprocess.Popen(
            [SERVER, "--host", "127.0.0.1", "--port", str(cls.port), "--db",
             os.path.join(cls.work, "affordances.db"), "--models", MODEL, "--static",
             os.path.join(cls.work, "no-static"), "--threads", "2",
             "--keep-alive-seconds", "1"],
            stdout=cls.log, stderr=subprocess.STDOUT)
        cls.base = "http://127.0.0.1:%d" % cls.port
        with GraspClient(cls.base, timeout=2, retries=0) as client:
            if not client.wait_until_ready(timeout=20):
                cls.tearDownClass()
                raise RuntimeError("the server did not become ready in 20 s")
        cls.image = os.path.join(cls.work, "red.png")
        with open(cls.image, "wb") as f:
            f.write(red_png())

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        try:
            status = cls.server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            cls.server.kill()
            status = cls.server.wait()
        cls.log.close()
        with open(cls.log.name, errors="replace") as f:
            log = f.read()
        shutil.rmtree(cls.work, ignore_errors=True)
        # SIGTERM drains and exits 0; in the sanitized build a status is also how a report that
        # comes at exit (a leak) reaches the test.
        if status != 0:
            raise AssertionError("the server exited with status %d on SIGTERM:\n%s" % (status, log))

    def setUp(self):
        self.client = GraspClient(self.base, timeout=10)

    def tearDown(self):
        self.client.close()

    def test_health(self):
        self.assertEqual(self.client.health()["status"], "ok")

    def test_recognize_from_a_path_and_from_bytes(self):
        from_path = self.client.recognize(self.image, object="mug")
        self.assertTrue(from_path["object"]["known"])
        self.assertEqual(from_path["grasp"], max(from_path["fused"], key=from_path["fused"].get))
        self.assertAlmostEqual(sum(from_path["fused"].values()), 1.0, places=9)
        with open(self.image, "rb") as f:
            from_bytes = self.client.recognize(f.read(), object="mug", roi=(0, 0, 16, 16))
        self.assertEqual(from_bytes["model"]["name"], "colour-test-model")
        self.assertEqual(sorted(from_bytes["fused"]), sorted(from_path["fused"]))

    def test_calls_share_one_keep_alive_connection(self):
        # Past httplib's default of 5 requests a connection: the server raises it to 10000.
        for _ in range(2):
            self.client.grasp_types()
            self.client.recognize(self.image)
        for _ in range(6):
            self.client.grasp_types()
        self.assertEqual(self.client.connections_opened, 1)

    def test_a_connection_the_server_closed_is_reopened(self):
        self.client.health()
        time.sleep(1.5)  # the server lets idle keep-alive connections go after 1 s (its flag)
        self.assertEqual(self.client.health()["status"], "ok")
        self.assertEqual(self.client.connections_opened, 2)

    def test_objects_crud_with_etags(self):
        created = self.client.put_object("client test jar", counts={"medium_wrap": 3})
        self.assertEqual(created["name"], "client test jar")
        fetched = self.client.get_object("client test jar")
        self.assertEqual(fetched["counts"], {"medium_wrap": 3})
        self.client.add_observations("client test jar", "power_sphere", 1)
        with self.assertRaises(GraspError) as stale:
            self.client.put_object("client test jar", counts={"medium_wrap": 1},
                                   if_match=fetched["etag"])
        self.assertEqual((stale.exception.status, stale.exception.code),
                         (412, "precondition_failed"))
        names = [o["name"] for o in self.client.list_objects()["objects"]]
        self.assertIn("client test jar", names)
        self.client.delete_object("client test jar")
        with self.assertRaises(GraspError) as gone:
            self.client.get_object("client test jar")
        self.assertEqual((gone.exception.status, gone.exception.code), (404, "not_found"))

    def test_tasks_and_instructions(self):
        self.client.put_object("client test kettle", counts={"medium_wrap": 3})
        created = self.client.put_task("client test kettle", "pour", counts={"lateral_tripod": 2})
        self.assertEqual(created["task"], "pour")
        fetched = self.client.get_task("client test kettle", "pour")
        self.assertEqual(fetched["counts"], {"lateral_tripod": 2})
        with self.assertRaises(GraspError) as stale:
            self.client.put_task("client test kettle", "pour", counts={"lateral_tripod": 1},
                                 if_match='"r0"')
        self.assertEqual(stale.exception.status, 412)
        result = self.client.recognize(self.image, instruction="pour from the client test kettle")
        self.assertEqual(result["object"]["name"], "client test kettle")
        self.assertEqual(result["affordance_source"], {"object": "client test kettle",
                                                      "task": "pour"})
        parsed = self.client.parse_instruction("hand me the client test kettle")
        self.assertEqual(parsed["task"], "hand_over")
        self.client.delete_task("client test kettle", "pour")
        with self.assertRaises(GraspError) as gone:
            self.client.get_task("client test kettle", "pour")
        self.assertEqual(gone.exception.status, 404)
        self.client.delete_object("client test kettle")

    def test_annotate_moves_the_counts(self):
        before = self.client.get_object("mug")["counts"].get("power_sphere", 0)
        made = self.client.annotate(self.image, "mug", "Sphere_4-finger", subject="client-test")
        self.assertEqual(made["object"], "mug")
        after = self.client.get_object("mug")["counts"]
        self.assertEqual(after.get("sphere_4_finger", 0), 1)
        self.assertEqual(self.client.get_annotation(made["id"])["id"], made["id"])
        listed = self.client.list_annotations(subject="client-test")
        self.assertEqual(listed["count"], 1)
        self.client.delete_annotation(made["id"])
        self.assertNotIn("sphere_4_finger", self.client.get_object("mug")["counts"])
        self.assertEqual(self.client.get_object("mug")["counts"].get("power_sphere", 0), before)

    def test_a_held_out_annotation_moves_nothing(self):
        before = self.client.get_object("mug")
        made = self.client.annotate(self.image, None, "tripod", subject="client-test-held-out",
                                    purpose="evaluation")
        self.assertEqual((made["purpose"], made["object"]), ("evaluation", ""))
        self.assertEqual(self.client.get_object("mug")["counts"], before["counts"])
        listed = self.client.list_annotations(purpose="evaluation",
                                              subject="client-test-held-out")
        self.assertEqual(listed["count"], 1)
        self.client.delete_annotation(made["id"])

    def test_bad_input_raises_the_servers_error(self):
        with self.assertRaises(GraspError) as bad:
            self.client.recognize(b"not an image", object="mug")
        self.assertIn(bad.exception.status, (400, 415))
        self.assertTrue(bad.exception.message)


class _Flaky(http.server.BaseHTTPRequestHandler):
    """503 with Retry-After for the first `failures` requests, then 200."""
    protocol_version = "HTTP/1.1"
    failures = 2
    seen = 0

    def do_GET(self):
        type(self).seen += 1
        ok = type(self).seen > type(self).failures
        body = b'{"status": "ok"}' if ok else b'{"error": {"code": "unavailable", "message": "loading", "status": 503}}'
        self.send_response(200 if ok else 503)
        if not ok:
            self.send_header("Retry-After", "0")
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


class GraspClientRetries(unittest.TestCase):
    def serve(self, failures):
        _Flaky.failures = failures
        _Flaky.seen = 0
        httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Flaky)
        thread = threading.Thread(target=httpd.serve_forever, daemon=True)
        thread.start()
        self.addCleanup(thread.join, 5)
        self.addCleanup(httpd.server_close)
        self.addCleanup(httpd.shutdown)
        return "http://127.0.0.1:%d" % httpd.server_address[1]

    def test_503_is_retried_with_backoff(self):
        with GraspClient(self.serve(failures=2), retries=3, backoff=0.01) as client:
            status, _, data = client.request("GET", "/anything")
        self.assertEqual(status, 200)
        self.assertEqual(_Flaky.seen, 3)

    def test_503_past_the_retries_raises(self):
        with GraspClient(self.serve(failures=10), retries=2, backoff=0.01) as client:
            with self.assertRaises(GraspError) as unavailable:
                client.request("GET", "/anything")
        self.assertEqual((unavailable.exception.status, unavailable.exception.code),
                         (503, "unavailable"))
        self.assertEqual(_Flaky.seen, 3)

    def test_refused_connections_are_retried_then_raised(self):
        client = GraspClient("http://127.0.0.1:%d" % free_port(), timeout=1, retries=2,
                             backoff=0.01)
        with self.assertRaises(ConnectionError):
            client.request("GET", "/health")
        self.assertEqual(client.connections_opened, 3)


if __name__ == "__main__":
    unittest.main()
