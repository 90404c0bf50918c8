"""Hostile and clumsy clients against the built grasp-server, over raw sockets on 127.0.0.1.

Each test is one fault of the hostile-clients issue: framing that could be read two ways, bodies
past the limit in every framing, requests smuggled behind an early answer, pipelining, slow and
idle clients, the drain, long URIs and paths. Every loop is bounded in count and in time.

Run by ctest with GRASP_SERVER (the binary) and GRASP_TEST_MODEL (a model directory) set.
"""

import json
import os
import resource
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest

SERVER = os.environ.get("GRASP_SERVER")
MODEL = os.environ.get("GRASP_TEST_MODEL")
ADMIN = "admin-key"
READER = "reader-key"
MAX_BODY_MB = 2
REQUEST_TIMEOUT = 2  # --request-timeout-seconds
# A sanitized build answers several times slower; the bounds stay far under what failed before
# (8-10 s, or never).
PROMPT = 3.0 if "ASAN_OPTIONS" in os.environ else 1.0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


class Server:
    """The binary on a free port, with keys, small limits and short timeouts."""

    def __init__(self, *extra):
        """`extra`: flags and values, each replacing the default of that flag (the server takes
        a flag once)."""
        self.work = tempfile.mkdtemp(prefix="grasp-hostile-")
        self.port = free_port()
        self.log = open(os.path.join(self.work, "server.log"), "wb")
        flags = {"--host": "127.0.0.1", "--port": str(self.port),
                 "--db": os.path.join(self.work, "affordances.db"), "--models": MODEL,
                 "--static": os.path.join(self.work, "no-static"), "--threads": "2",
                 "--api-key": ADMIN, "--read-key": READER, "--max-body-mb": str(MAX_BODY_MB),
                 "--request-timeout-seconds": str(REQUEST_TIMEOUT), "--keep-alive-seconds": "5",
                 "--drain-seconds": "3"}
        flags.update(zip(extra[::2], extra[1::2]))
        self.process = subprocess.Popen(
            [SERVER] + [item for pair in flags.items() for item in pair],
            stdout=self.log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError("the server exited: " + self.log_text())
            try:
                responses, _ = exchange(self.port, get("/health"), limit=1, timeout=2)
                if responses and responses[0][0] == 200:
                    return
            except OSError:
                pass
            time.sleep(0.05)
        self.stop()
        raise RuntimeError("the server did not become ready in 30 s")

    def log_text(self):
        self.log.flush()
        with open(os.path.join(self.work, "server.log"), errors="replace") as f:
            return f.read()[-4000:]

    def alive(self):
        return self.process.poll() is None

    def stop(self):
        """Kills the server and removes its folder (database and log): a run leaves nothing in
        /tmp. Read `log_text()` first where a failure's message needs it."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait(10)
        self.log.close()
        shutil.rmtree(self.work, ignore_errors=True)


def get(path, key=None, extra=""):
    auth = "Authorization: Bearer %s\r\n" % key if key else ""
    return ("GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\n%s%s\r\n" % (path, auth, extra)).encode()


def connect(port, timeout=5.0):
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def read_responses(sock, limit=10, timeout=5.0, closing=False):
    """Reads responses until the server closes, `timeout`, or `limit` responses (with `closing`,
    then whether the server closes within half a second): ([(status, headers, body)], closed)."""
    sock.settimeout(0.2)
    data = b""
    responses = []
    closed = False
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        while True:
            end = data.find(b"\r\n\r\n")
            if end < 0:
                break
            head = data[:end].decode("latin-1").split("\r\n")
            status = int(head[0].split()[1])
            headers = {}
            for line in head[1:]:
                name, _, value = line.partition(":")
                headers[name.strip().lower()] = value.strip()
            if status == 100:
                responses.append((100, headers, b""))
                data = data[end + 4:]
                continue
            length = int(headers.get("content-length", "0"))
            if len(data) < end + 4 + length:
                break
            responses.append((status, headers, data[end + 4:end + 4 + length]))
            data = data[end + 4 + length:]
        if len(responses) >= limit:
            if data or not closing:
                break
            deadline = min(deadline, time.monotonic() + 0.5)
        try:
            chunk = sock.recv(65536)
        except socket.timeout:
            continue
        except ConnectionResetError:
            closed = True
            break
        if not chunk:
            closed = True
            break
        data += chunk
    return [r for r in responses], closed


def exchange(port, request, limit=10, timeout=5.0, closing=False):
    """Sends `request` in one write, then reads as read_responses does."""
    with connect(port) as s:
        s.sendall(request)
        responses, closed = read_responses(s, limit, timeout, closing)
    return [(status, body) for status, _, body in responses], closed


class HostileClientsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not SERVER or not MODEL or not os.path.exists(os.path.join(MODEL, "model.json")):
            raise unittest.SkipTest("skipped: needs GRASP_SERVER and GRASP_TEST_MODEL")
        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, max(soft, 4096)), hard))
        cls.server = Server()
        cls.port = cls.server.port
        put = (b'PUT /v1/objects/mug HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer ' +
               ADMIN.encode() + b'\r\nContent-Type: application/json\r\nContent-Length: 30\r\n'
               b'\r\n{"counts": {"medium_wrap": 3}}')
        assert exchange(cls.port, put, limit=1)[0][0][0] in (200, 201)

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()

    def tearDown(self):
        self.assertTrue(self.server.alive(), "the server died: " + self.server.log_text())

    def mug_exists(self):
        return exchange(self.port, get("/v1/objects/mug", ADMIN), limit=1)[0][0][0] == 200

    def assert_prompt(self, path, key=READER):
        """`path` answers 200 within PROMPT seconds, five times over."""
        for _ in range(5):
            start = time.monotonic()
            responses, _ = exchange(self.port, get(path, key), limit=1, timeout=PROMPT + 5)
            took = time.monotonic() - start
            self.assertTrue(responses and responses[0][0] == 200, (path, responses))
            self.assertLess(took, PROMPT, "%s took %.2f s" % (path, took))

    # 5. Pipelined requests were silently dropped (3 GETs in one write, 1 answer).
    def test_pipelined_requests_are_answered_in_order(self):
        request = get("/health") + get("/v1/objects/mug", READER) + get("/v1/nothing", READER)
        responses, _ = exchange(self.port, request, limit=3)
        self.assertEqual([status for status, _ in responses], [200, 200, 404])
        self.assertIn(b'"mug"', responses[1][1])

    # The HTTP library answered any number of overlapping ranges, building every part in memory
    # (2700 ranges in 8 KiB of header: 52 MB for the 19 KB index.html, with no key), and under 200.
    def test_ranges_are_ignored_and_every_answer_is_whole(self):
        whole = exchange(self.port, get("/v1/objects/mug", READER), limit=1)[0][0]
        self.assertEqual(whole[0], 200)
        for ranges in ["bytes=0-0", "bytes=" + ",".join(["0-"] * 1000)]:
            with connect(self.port) as s:
                s.sendall(get("/v1/objects/mug", READER, "Range: %s\r\n" % ranges))
                responses, _ = read_responses(s, limit=1)
            status, headers, body = responses[0]
            self.assertEqual(status, 200, ranges[:20])
            self.assertNotIn("content-range", headers)
            self.assertEqual(body, whole[1], "the answer is the whole object, once")

    # A body sent to a path with no route was read whole (up to --max-body-mb, with no key)
    # before the 404; now the head alone answers it, with nothing asked for the body.
    def test_a_body_for_no_route_is_refused_before_it_is_read(self):
        for path, status, words in [(b"/v1/nothing", 404, b"no route POST /v1/nothing"),
                                    (b"/v1/objects/mug", 405, b"it takes GET, HEAD, PUT, DELETE")]:
            request = (b"POST " + path + b" HTTP/1.1\r\nHost: x\r\nContent-Length: 1000000\r\n"
                       b"Expect: 100-continue\r\n\r\n")
            with connect(self.port) as s:
                s.sendall(request)
                responses, _ = read_responses(s, limit=1)
            self.assertEqual(responses[0][0], status, "a 100 Continue, or the body read first")
            self.assertIn(words, responses[0][2])
        with connect(self.port) as s:
            s.sendall(b"DELETE /v1/grasp-types HTTP/1.1\r\nHost: x\r\n\r\n")
            self.assertTrue(s.recv(64).startswith(b"HTTP/1.1 405 Method Not Allowed\r\n"))

    # A header line the handlers' library cannot read (over 8190 bytes) was answered as a body
    # "that could not be read as its Content-Type says"; the longest it can read is answered.
    def test_a_header_line_too_long_to_read_is_431_and_the_longest_readable_is_answered(self):
        longest = "X-Long: " + "v" * (8190 - len("X-Long: "))
        self.assertEqual(exchange(self.port, get("/health", extra=longest + "\r\n"),
                                  limit=1)[0][0][0], 200)
        status, body = exchange(self.port, get("/health", extra=longest + "v\r\n"), limit=1)[0][0]
        self.assertEqual(status, 431)
        self.assertIn(b"header line is over 8190 bytes", body)

    # 4. Ambiguous framing got no answer at all, or was accepted.
    def test_ambiguous_framing_is_refused_and_the_connection_closed(self):
        smuggled = get("/v1/objects", READER)
        for framing in [b"Content-Length: 5\r\nContent-Length: 6\r\n",
                        b"Content-Length: -1\r\n", b"Content-Length: 12abc\r\n",
                        b"Content-Length: 18446744073709551616\r\n",
                        b"Transfer-Encoding: gzip, chunked\r\n",
                        b"Transfer-Encoding: chunked\r\nContent-Length: 5\r\n"]:
            with self.subTest(framing=framing):
                request = (b"PUT /v1/objects/mug HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                           ADMIN.encode() + b"\r\n" + framing + b"\r\n0\r\n\r\nhello" + smuggled)
                responses, closed = exchange(self.port, request, limit=1, closing=True)
                self.assertEqual([status for status, _ in responses], [400], responses)
                self.assertTrue(closed, "the connection stayed open after ambiguous framing")
        self.assertTrue(self.mug_exists())

    # 5. After the 400 for a multipart of too many parts, the rest of the body ran as requests
    # (a smuggled DELETE removed an object, on the keyed server too).
    def test_nothing_in_a_refused_body_runs(self):
        delete = b"DELETE /v1/objects/mug HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + \
            ADMIN.encode() + b"\r\nContent-Length: 0\r\n\r\n"
        parts = b"".join(b'--b\r\nContent-Disposition: form-data; name="f"\r\n\r\nx\r\n'
                         for _ in range(1100))
        body = parts + b"--b--\r\n" + delete
        request = (b"POST /v1/recognize HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                   READER.encode() + b"\r\nContent-Type: multipart/form-data; boundary=b\r\n"
                   b"Content-Length: " + str(len(body)).encode() + b"\r\n\r\n" + body)
        responses, _ = exchange(self.port, request, limit=1, timeout=3)
        self.assertEqual([status for status, _ in responses], [413], responses)
        self.assertIn(b"parts", responses[0][1])
        self.assertTrue(self.mug_exists(), "the DELETE inside the body ran")
        # A refusal before the body was read (no key) closes the connection: the body's bytes,
        # a DELETE among them, are never read as a request.
        request = (b"POST /v1/objects/mug/observations HTTP/1.1\r\nHost: x\r\n"
                   b"Content-Type: application/json\r\nContent-Length: 10000\r\n\r\n" + delete)
        responses, closed = exchange(self.port, request, limit=1, timeout=3, closing=True)
        self.assertEqual([status for status, _ in responses], [401], responses)
        self.assertTrue(closed)
        self.assertTrue(self.mug_exists(), "the DELETE after the 401 ran")

    # 4. --max-body-mb was not applied to chunked bodies (256 MiB without a key: RSS +270 MiB).
    def test_chunked_floods_are_cut_off(self):
        for key, status in [(None, 401), (ADMIN, 413)]:
            with self.subTest(key=key):
                before = rss_kib(self.server.process.pid)
                auth = b"Authorization: Bearer " + key.encode() + b"\r\n" if key else b""
                chunk = b"%x\r\n" % (1 << 20) + b"a" * (1 << 20) + b"\r\n"
                sent = 0
                with connect(self.port) as s:
                    s.sendall(b"PUT /v1/objects/flood HTTP/1.1\r\nHost: x\r\n" + auth +
                              b"Content-Type: application/json\r\n"
                              b"Transfer-Encoding: chunked\r\n\r\n")
                    deadline = time.monotonic() + 20
                    try:
                        while sent < (256 << 20) and time.monotonic() < deadline:
                            s.sendall(chunk)
                            sent += len(chunk)
                    except (BrokenPipeError, ConnectionResetError, socket.timeout):
                        pass
                    responses, _ = read_responses(s, limit=1, timeout=5)
                grown = (rss_kib(self.server.process.pid) - before) / 1024
                self.assertEqual([r[0] for r in responses], [status])
                self.assertLess(sent, 64 << 20, "the server read %d MiB" % (sent >> 20))
                self.assertLess(grown, 32, "RSS grew %.0f MiB" % grown)

    # 4. "Expect: 100-continue" with 40 MB got "100 Continue" instead of 413.
    def test_expect_continue_is_answered_before_the_body(self):
        head = (b"PUT /v1/objects/big HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                ADMIN.encode() + b"\r\nContent-Type: application/json\r\n"
                b"Expect: 100-continue\r\nContent-Length: 40000000\r\n\r\n")
        responses, closed = exchange(self.port, head, limit=1, timeout=3, closing=True)
        self.assertEqual([status for status, _ in responses], [413], responses)
        self.assertTrue(closed)
        body = b'{"counts": {"medium_wrap": 1}}'
        with connect(self.port) as s:
            s.sendall(b"PUT /v1/objects/small HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                      ADMIN.encode() + b"\r\nContent-Type: application/json\r\n"
                      b"Expect: 100-continue\r\nContent-Length: " + str(len(body)).encode() +
                      b"\r\n\r\n")
            interim, _ = read_responses(s, limit=1, timeout=3)
            self.assertEqual([r[0] for r in interim], [100])
            s.sendall(body)
            final, _ = read_responses(s, limit=1, timeout=3)
            self.assertEqual([r[0] for r in final], [201])

    # 9. A 9 KB URI answered HTTP 414 with "status": 400 in the body.
    def test_a_long_uri_is_414_in_status_and_body(self):
        responses, _ = exchange(self.port, get("/v1/objects/" + "a" * 9000, READER), limit=1)
        self.assertEqual(responses[0][0], 414)
        self.assertIn(b'"status":414', responses[0][1])
        # 8191 and 8192 bytes, where the HTTP library's own limit (8192 with the CRLF) once
        # answered 414 with a body saying 413.
        for length in (8191, 8192):
            path = "/v1/objects/" + "a" * (length - len("GET /v1/objects/ HTTP/1.1"))
            responses, _ = exchange(self.port, get(path, READER), limit=1)
            self.assertEqual(responses[0][0], 414, length)
            self.assertIn(b'"status":414', responses[0][1])
            self.assertIn(b"the request line is over 8190 bytes", responses[0][1])
        # Under /v2 the refusal takes the Open Inference Protocol's shape, as every answer there.
        responses, _ = exchange(self.port, get("/v2/models/" + "a" * 9000, READER), limit=1)
        self.assertEqual(responses[0][0], 414)
        body = json.loads(responses[0][1])
        self.assertIsInstance(body["error"], str)
        # Just under the limit: a path the route regex walks character by character, and a name
        # far longer than any the server takes.
        responses, _ = exchange(self.port, get("/v1/objects/" + "a" * 8100, READER), limit=1)
        self.assertEqual(responses[0][0], 400)
        self.assertIn(b"longer than 100 bytes", responses[0][1])

    # 9. Multipart framing faults all said "a POST or PUT without a body still needs
    # Content-Length: 0".
    def test_multipart_faults_say_what_is_wrong(self):
        long_name = b"n" * 5000
        for body, words in [(b"no parts at all", b"opens the first part"),
                            (b'--b\r\nContent-Disposition: form-data; name="' + long_name +
                             b'"\r\n\r\nx\r\n--b--\r\n', b"header line over")]:
            request = (b"POST /v1/recognize HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                       READER.encode() + b"\r\nContent-Type: multipart/form-data; boundary=b\r\n"
                       b"Content-Length: " + str(len(body)).encode() + b"\r\n\r\n" + body)
            responses, _ = exchange(self.port, request, limit=1)
            self.assertEqual(responses[0][0], 400)
            self.assertIn(words, responses[0][1])
            self.assertNotIn(b"Content-Length: 0", responses[0][1])

    def test_a_compressed_body_is_refused(self):
        request = (b"PUT /v1/objects/zip HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                   ADMIN.encode() + b"\r\nContent-Encoding: gzip\r\nContent-Length: 4\r\n\r\nabcd")
        responses, _ = exchange(self.port, request, limit=1)
        self.assertEqual(responses[0][0], 415)

    # 6. 25-60 clients sending a byte a second hung every route, /health included.
    def test_slow_clients_starve_no_one(self):
        slow = [connect(self.port) for _ in range(100)]
        stop = threading.Event()

        def trickle():
            request = get("/v1/objects", READER)
            for i in range(len(request)):
                if stop.wait(0.25):
                    return
                for s in slow:
                    try:
                        s.send(request[i:i + 1])
                    except OSError:
                        pass

        sender = threading.Thread(target=trickle)
        sender.start()
        try:
            time.sleep(0.5)
            self.assert_prompt("/health", None)
            self.assert_prompt("/metrics")
            # Past --request-timeout-seconds, each slow client has its 408 and is let go.
            time.sleep(REQUEST_TIMEOUT + 1)
        finally:
            stop.set()
            sender.join()
        timed_out = 0
        for s in slow:
            responses, closed = read_responses(s, limit=1, timeout=2, closing=True)
            timed_out += bool(closed and responses and responses[0][0] == 408)
            s.close()
        self.assertEqual(timed_out, len(slow))

    # 6. 300 idle keep-alive connections made the next request wait 8-10 s: each held one of the
    # server's threads for as long as its client kept it warm.
    def test_idle_connections_starve_no_one(self):
        idle = []
        warm = []
        stop = threading.Event()

        def keep_warm():
            # Each warm connection asks for /health once a second and reads what has come:
            # idle most of the time, never idle long enough to be let go.
            while not stop.is_set():
                for s in warm:
                    try:
                        s.sendall(get("/health"))
                    except OSError:
                        pass
                until = time.monotonic() + 1.0
                while time.monotonic() < until and not stop.is_set():
                    ready, _, _ = select.select(warm, [], [], 0.1)
                    for s in ready:
                        try:
                            s.recv(65536)
                        except OSError:
                            pass

        try:
            for _ in range(200):
                idle.append(connect(self.port))
            for _ in range(300):
                warm.append(connect(self.port))
            warmer = threading.Thread(target=keep_warm)
            warmer.start()
            try:
                time.sleep(0.2)
                self.assert_prompt("/health", None)
                self.assert_prompt("/metrics")
            finally:
                stop.set()
                warmer.join()
        finally:
            for s in idle + warm:
                s.close()

    # The header deadline holds for a client that sends half a head and stops.
    def test_a_stalled_head_gets_408(self):
        with connect(self.port) as s:
            s.sendall(b"GET /health HTTP/1.1\r\nHost:")
            start = time.monotonic()
            responses, closed = read_responses(s, limit=1, timeout=REQUEST_TIMEOUT + 3,
                                               closing=True)
            took = time.monotonic() - start
        self.assertEqual([r[0] for r in responses], [408])
        self.assertTrue(closed)
        self.assertLess(took, REQUEST_TIMEOUT + 2)


class ConnectionLimitTest(unittest.TestCase):
    """Past --max-connections, idle connections make room, then slow ones; busy ones never."""

    def setUp(self):
        if not SERVER or not MODEL or not os.path.exists(os.path.join(MODEL, "model.json")):
            raise unittest.SkipTest("skipped: needs GRASP_SERVER and GRASP_TEST_MODEL")
        self.server = Server("--max-connections", "20")

    def tearDown(self):
        self.server.stop()

    def test_idle_and_slow_connections_make_room(self):
        held = []
        try:
            for _ in range(20):
                held.append(connect(self.server.port))
            responses, _ = exchange(self.server.port, get("/health"), limit=1)
            self.assertEqual(responses[0][0], 200)
            for s in held:
                s.sendall(b"GET /health HTTP/1.1\r\n")  # slow: a head begun, never finished
            time.sleep(0.2)
            responses, _ = exchange(self.server.port, get("/health"), limit=1)
            self.assertEqual(responses[0][0], 200)
        finally:
            for s in held:
                s.close()


class DrainTest(unittest.TestCase):
    # 6. SIGTERM's drain never finished while slow clients trickled.
    def test_the_drain_ends_in_time_while_slow_clients_trickle(self):
        if not SERVER or not MODEL or not os.path.exists(os.path.join(MODEL, "model.json")):
            raise unittest.SkipTest("skipped: needs GRASP_SERVER and GRASP_TEST_MODEL")
        server = Server("--request-timeout-seconds", "60")
        slow = [connect(server.port) for _ in range(20)]
        try:
            for s in slow:
                s.send(b"GET /he")
            start = time.monotonic()
            server.process.send_signal(signal.SIGTERM)
            status = server.process.wait(3 + 5)
            took = time.monotonic() - start
            self.assertEqual(status, 0, server.log_text())
            self.assertLess(took, 3 + 1, "the drain took %.1f s" % took)
        finally:
            for s in slow:
                s.close()
            server.stop()


if __name__ == "__main__":
    unittest.main(verbosity=2)
