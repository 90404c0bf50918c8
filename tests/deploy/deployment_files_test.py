"""The deployment files README's "Beyond one machine" runs: docker/compose.yaml, the Kubernetes
manifests in deploy/kubernetes/ and the nginx configuration they share. No container engine or
cluster runs here, so this checks what would otherwise fail only on a user's: every GRASP_
variable is one the server reads (its --help lists them), the replicas run the image `make image`
builds and reach PostgreSQL by a postgresql:// URL, probes and Services point at the port and the
/health the server answers, and nginx accepts the configuration (`nginx -t`).

usage: deployment_files_test.py GRASP_SERVER SOURCE_DIR
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import yaml

SERVER, SOURCE = sys.argv[1], sys.argv[2]


def read(path):
    with open(os.path.join(SOURCE, path)) as f:
        return f.read()


def server_variables():
    text = subprocess.run([SERVER, "--help"], capture_output=True, text=True, check=True).stdout
    return set(re.findall(r"\bGRASP_[A-Z_]+\b", text))


def image_tag():
    version = re.search(r"project\(grasp_server VERSION ([0-9.]+)", read("CMakeLists.txt"))
    return "grasp-server:" + version.group(1)


class Compose(unittest.TestCase):
    def setUp(self):
        self.compose = yaml.safe_load(read("docker/compose.yaml"))
        self.services = self.compose["services"]

    def test_replicas_run_the_image_make_image_builds(self):
        self.assertTrue(self.services["grasp"]["image"].endswith(image_tag()))

    def test_every_variable_is_a_flag_of_the_server(self):
        known = server_variables()
        for name in self.services["grasp"]["environment"]:
            self.assertIn(name, known)

    def test_replicas_share_postgresql_and_publish_no_port(self):
        grasp = self.services["grasp"]
        self.assertRegex(grasp["environment"]["GRASP_DB"], r"^postgresql://[^@]+@postgres:5432/")
        self.assertNotIn("ports", grasp)
        self.assertEqual(grasp["depends_on"]["postgres"]["condition"], "service_healthy")

    def test_nginx_mounts_the_replicas_configuration(self):
        mounts = [v.split(":") for v in self.services["nginx"]["volumes"]]
        source = os.path.normpath(os.path.join(SOURCE, "docker", mounts[0][0]))
        self.assertTrue(os.path.isfile(source), source)
        self.assertEqual(mounts[0][1], "/etc/nginx/conf.d/default.conf")


class Kubernetes(unittest.TestCase):
    def setUp(self):
        docs = list(yaml.safe_load_all(read("deploy/kubernetes/grasp-server.yaml")))
        self.by_kind = {d["kind"]: d for d in docs}

    def test_the_deployment_is_ready_on_health_and_reads_its_secret(self):
        pod = self.by_kind["Deployment"]["spec"]["template"]["spec"]
        container = pod["containers"][0]
        self.assertTrue(container["image"].endswith(image_tag()))
        self.assertEqual(container["readinessProbe"]["httpGet"]["path"], "/health")
        self.assertEqual(container["ports"][0]["containerPort"], 8080)
        env = {e["name"]: e for e in container["env"]}
        self.assertEqual(env["GRASP_DB"]["valueFrom"]["secretKeyRef"]["key"], "database-url")
        self.assertEqual(env["GRASP_API_KEY"]["valueFrom"]["secretKeyRef"]["key"], "api-key")
        known = server_variables()
        for name in list(env) + list(self.by_kind["ConfigMap"]["data"]):
            self.assertIn(name, known)
        drain = int(self.by_kind["ConfigMap"]["data"]["GRASP_DRAIN_SECONDS"])
        self.assertGreater(pod["terminationGracePeriodSeconds"], drain)

    def test_the_service_selects_the_pods(self):
        labels = self.by_kind["Deployment"]["spec"]["template"]["metadata"]["labels"]
        selector = self.by_kind["Service"]["spec"]["selector"]
        self.assertTrue(selector.items() <= labels.items())
        self.assertEqual(self.by_kind["Service"]["spec"]["ports"][0]["targetPort"], "http")

    def test_the_postgres_statefulset_serves_the_url_the_secret_names(self):
        docs = {d["kind"]: d for d in yaml.safe_load_all(read("deploy/kubernetes/postgres.yaml"))}
        self.assertEqual(docs["Service"]["metadata"]["name"], "postgres")
        env = {e["name"]: e for e in
               docs["StatefulSet"]["spec"]["template"]["spec"]["containers"][0]["env"]}
        self.assertEqual(env["POSTGRES_DB"]["value"], "grasp")
        self.assertEqual(env["POSTGRES_USER"]["value"], "grasp")


class Nginx(unittest.TestCase):
    def test_nginx_accepts_the_replicas_configuration(self):
        nginx = shutil.which("nginx") or "/usr/sbin/nginx"
        if not os.path.exists(nginx):
            self.skipTest("nginx is not installed")
        with tempfile.TemporaryDirectory() as work:
            # The compose service name resolves only inside compose: test it as loopback.
            conf = read("deploy/nginx/replicas.conf").replace("server grasp:8080", "server 127.0.0.1:8080")
            with open(os.path.join(work, "nginx.conf"), "w") as f:
                f.write("pid %s/nginx.pid; error_log stderr; events {} http { %s }" % (work, conf))
            result = subprocess.run([nginx, "-t", "-c", os.path.join(work, "nginx.conf"), "-p", work],
                                    capture_output=True, text=True)
            self.assertEqual(result.returncode, 0, result.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
