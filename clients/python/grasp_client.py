"""A client for grasp-server's /v1 API, with the Python standard library only.

    from grasp_client import GraspClient
    with GraspClient("http://127.0.0.1:8080") as client:
        result = client.recognize("photo.jpg", object="mug")
        print(result["grasp"], result["probability"])

One keep-alive connection per client (not shared between threads: make one client per thread).
Every call has a timeout; 503 answers (the model still loading, the server draining) and failed
connections are retried with exponential backoff. Errors raise GraspError, carrying the server's
{"error": {"code", "message", "status"}}.
"""

import http.client
import json
import os
import random
import socket
import time
import urllib.parse
import uuid

__all__ = ["GraspClient", "GraspError"]


class GraspError(Exception):
    """A 4xx or 5xx answer: `status`, the server's `code` ("not_found", ...) and `message`."""

    def __init__(self, status, code, message, body=None):
        super().__init__("%s %s: %s" % (status, code, message))
        self.status = status
        self.code = code
        self.message = message
        self.body = body


# Failures where the request may not have reached the server (or a reused keep-alive
# connection had been closed by it): worth a fresh connection and another try.
_CONNECTION_ERRORS = (ConnectionError, http.client.RemoteDisconnected,
                      http.client.CannotSendRequest, http.client.BadStatusLine, socket.timeout,
                      OSError)


def _read_image(image):
    if isinstance(image, (bytes, bytearray, memoryview)):
        return bytes(image)
    with open(os.fspath(image), "rb") as f:
        return f.read()


def _multipart(fields, files):
    """Encodes text fields and (name, filename, bytes) files as multipart/form-data."""
    boundary = "grasp-" + uuid.uuid4().hex
    parts = []
    for name, value in fields:
        parts.append(("--%s\r\nContent-Disposition: form-data; name=\"%s\"\r\n\r\n"
                      % (boundary, name)).encode() + str(value).encode() + b"\r\n")
    for name, filename, data in files:
        parts.append(("--%s\r\nContent-Disposition: form-data; name=\"%s\"; filename=\"%s\"\r\n"
                      "Content-Type: application/octet-stream\r\n\r\n"
                      % (boundary, name, filename)).encode() + data + b"\r\n")
    parts.append(("--%s--\r\n" % boundary).encode())
    return b"".join(parts), "multipart/form-data; boundary=" + boundary


class GraspClient:
    def __init__(self, base_url="http://127.0.0.1:8080", api_key=None, timeout=30.0, retries=3,
                 backoff=0.2, max_backoff=5.0):
        url = urllib.parse.urlsplit(base_url)
        if url.scheme not in ("http", "https"):
            raise ValueError("base_url must be http:// or https://, not %r" % base_url)
        self._scheme = url.scheme
        self._host = url.hostname or "127.0.0.1"
        self._port = url.port or (443 if url.scheme == "https" else 80)
        self._prefix = url.path.rstrip("/")
        self.api_key = api_key
        self.timeout = timeout
        self.retries = retries
        self.backoff = backoff
        self.max_backoff = max_backoff
        self._connection = None
        self.connections_opened = 0  # how many TCP connections this client has made

    def close(self):
        if self._connection is not None:
            self._connection.close()
            self._connection = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- transport ---------------------------------------------------------------------------

    def _connect(self):
        if self._connection is None:
            cls = (http.client.HTTPSConnection if self._scheme == "https"
                   else http.client.HTTPConnection)
            self._connection = cls(self._host, self._port, timeout=self.timeout)
            self.connections_opened += 1
        return self._connection

    def _sleep(self, attempt, retry_after=None):
        delay = min(self.max_backoff, self.backoff * (2 ** attempt))
        if retry_after:
            try:
                delay = max(delay, min(self.max_backoff, float(retry_after)))
            except ValueError:
                pass
        time.sleep(delay * (0.5 + random.random() / 2))  # jitter, so clients do not march together

    def request(self, method, path, body=None, content_type=None, headers=None, query=None,
                retry_unavailable=True, expect_json=True):
        """Sends one request, retrying 503s and connection failures; returns (status, headers,
        body). Raises GraspError for any other 4xx or 5xx."""
        url = self._prefix + path
        if query:
            pairs = [(k, v) for k, v in query.items() if v is not None]
            if pairs:
                url += "?" + urllib.parse.urlencode(pairs)
        all_headers = {"Accept": "application/json"}
        if content_type:
            all_headers["Content-Type"] = content_type
        if self.api_key:
            all_headers["Authorization"] = "Bearer " + self.api_key
        all_headers.update(headers or {})
        if body is None and method in ("POST", "PUT"):
            body = b""  # httplib needs a Content-Length on every POST and PUT
        attempt = 0
        while True:
            reused = self._connection is not None
            try:
                connection = self._connect()
                connection.request(method, url, body=body, headers=all_headers)
                response = connection.getresponse()
                data = response.read()
                if response.getheader("Connection", "").lower() == "close":
                    self.close()
            except _CONNECTION_ERRORS:
                self.close()
                # A kept-alive connection the server had already closed: try once more at once.
                if reused and attempt == 0:
                    attempt += 1
                    continue
                if attempt >= self.retries:
                    raise
                self._sleep(attempt)
                attempt += 1
                continue
            if response.status == 503 and retry_unavailable and attempt < self.retries:
                self._sleep(attempt, response.getheader("Retry-After"))
                attempt += 1
                continue
            if response.status >= 400:
                raise self._error(response.status, data)
            return response.status, response, data

    @staticmethod
    def _error(status, data):
        try:
            body = json.loads(data)
            error = body["error"]
            if isinstance(error, dict):
                return GraspError(status, error.get("code"), error.get("message"), body)
            return GraspError(status, None, str(error), body)
        except (ValueError, KeyError, TypeError):
            return GraspError(status, None, data.decode("utf-8", "replace"), None)

    def _json(self, method, path, payload=None, **kwargs):
        body = None if payload is None else json.dumps(payload).encode()
        status, response, data = self.request(
            method, path, body=body, content_type="application/json" if body else None, **kwargs)
        return json.loads(data) if data else None

    # -- the API -----------------------------------------------------------------------------

    def health(self):
        """GET /health without retrying: {"status": "ok" | "loading" | "failed", ...}."""
        try:
            return self._json("GET", "/health", retry_unavailable=False)
        except GraspError as e:
            if e.status == 503 and e.body:
                return e.body
            raise

    def wait_until_ready(self, timeout=30.0, interval=0.1):
        """Polls /health until it says ok; False if it did not within `timeout` seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                if self.health().get("status") == "ok":
                    return True
            except (GraspError, *_CONNECTION_ERRORS):
                pass
            time.sleep(interval)
        return False

    def recognize(self, image, object=None, roi=None, affordance=None, smoothing=None, task=None,
                  instruction=None):
        """p(g|i,o) for one image (a path or the encoded bytes) and an optional object name.
        roi is (x, y, width, height) in pixels. task ("drink") uses the object's affordance for
        that task when it has one; instruction (English text) names the object and the task when
        object and task are not given."""
        fields = [("object", object)] if object else []
        if task:
            fields.append(("task", task))
        if instruction:
            fields.append(("instruction", instruction))
        if roi is not None:
            fields.append(("roi", ",".join(str(int(v)) for v in roi)))
        if affordance is not None:
            fields.append(("affordance", affordance))
        if smoothing is not None:
            fields.append(("smoothing", smoothing))
        body, content_type = _multipart(fields, [("image", "image", _read_image(image))])
        status, response, data = self.request("POST", "/v1/recognize", body, content_type)
        return json.loads(data)

    def grasp_types(self):
        return self._json("GET", "/v1/grasp-types")["grasp_types"]

    def models(self):
        return self._json("GET", "/v1/models")

    def list_objects(self):
        return self._json("GET", "/v1/objects")

    def get_object(self, name):
        """The object with its affordance and counts; its ETag is in ["etag"]."""
        status, response, data = self.request("GET", "/v1/objects/" + self._segment(name))
        out = json.loads(data)
        out["etag"] = response.getheader("ETag")
        return out

    def put_object(self, name, counts=None, affordance=None, aliases=None, if_match=None):
        """Creates or edits an object; if_match (an ETag from get_object) refuses a stale edit
        with GraspError status 412."""
        payload = {}
        if counts is not None:
            payload["counts"] = counts
        if affordance is not None:
            payload["affordance"] = affordance
        if aliases is not None:
            payload["aliases"] = list(aliases)
        headers = {"If-Match": if_match} if if_match else None
        return self._json("PUT", "/v1/objects/" + self._segment(name), payload, headers=headers)

    def delete_object(self, name, if_match=None):
        headers = {"If-Match": if_match} if if_match else None
        self.request("DELETE", "/v1/objects/" + self._segment(name), headers=headers)

    def add_observations(self, name, grasp, count=1):
        return self._json("POST", "/v1/objects/%s/observations" % self._segment(name),
                          {"grasp": grasp, "count": count})

    def _task_path(self, name, task):
        return "/v1/objects/%s/tasks/%s" % (self._segment(name), self._segment(task))

    def get_task(self, name, task):
        """One task's affordance of an object, p(g|o,t); its ETag is in ["etag"]."""
        status, response, data = self.request("GET", self._task_path(name, task))
        out = json.loads(data)
        out["etag"] = response.getheader("ETag")
        return out

    def put_task(self, name, task, counts=None, affordance=None, if_match=None):
        """Creates or edits a task of an existing object, as put_object does the object."""
        payload = {}
        if counts is not None:
            payload["counts"] = counts
        if affordance is not None:
            payload["affordance"] = affordance
        headers = {"If-Match": if_match} if if_match else None
        return self._json("PUT", self._task_path(name, task), payload, headers=headers)

    def delete_task(self, name, task, if_match=None):
        headers = {"If-Match": if_match} if if_match else None
        self.request("DELETE", self._task_path(name, task), headers=headers)

    def parse_instruction(self, instruction):
        """The object and task an English instruction names, with the evidence."""
        return self._json("POST", "/v1/instructions/parse", {"instruction": instruction})

    def annotate(self, image, object, grasp, subject=None, source=None, purpose=None, task=None):
        """Labels an image with the grasp a person used.

        purpose: "affordance" (the server's default: the object's counts move by one, and it is a
        training example), "training" (an example only; object may be None) or "evaluation"
        (held out: nothing changes, training never reads it; object may be None).
        """
        fields = [("object", object or ""), ("grasp", grasp)]
        if subject:
            fields.append(("subject", subject))
        if source:
            fields.append(("source", source))
        if purpose:
            fields.append(("purpose", purpose))
        if task:
            fields.append(("task", task))
        body, content_type = _multipart(fields, [("image", "image", _read_image(image))])
        status, response, data = self.request("POST", "/v1/annotations", body, content_type)
        return json.loads(data)

    def list_annotations(self, **filters):
        return self._json("GET", "/v1/annotations", query=filters)

    def get_annotation(self, annotation_id):
        return self._json("GET", "/v1/annotations/%d" % int(annotation_id))

    def delete_annotation(self, annotation_id):
        self.request("DELETE", "/v1/annotations/%d" % int(annotation_id))

    @staticmethod
    def _segment(name):
        return urllib.parse.quote(name, safe="")
