// The built grasp-server's GET /openapi.json, validated by an independent OpenAPI validator
// (@apidevtools/swagger-parser: the OpenAPI 3.0 schema, and every $ref resolved). Exits 77, a
// ctest skip with the reason printed, when npm cannot install the validator.
//
//   node validate.mjs --server build/grasp-server --model build/test-models/colour
import { spawn } from "node:child_process";
import fs from "node:fs";
import net from "node:net";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { parseArgs } from "node:util";

import { ensureNpmPackage } from "../../support/npm_package.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const { values: args } = parseArgs({ options: { server: { type: "string" }, model: { type: "string" } } });

function skip(reason) {
  console.log(`SKIP: ${reason}`);
  process.exit(77);
}

function freePort() {
  return new Promise((resolve, reject) => {
    const probe = net.createServer();
    probe.on("error", reject);
    probe.listen(0, "127.0.0.1", () => {
      const { port } = probe.address();
      probe.close(() => resolve(port));
    });
  });
}

async function fetchDocument(child, base) {
  const deadline = Date.now() + 30_000;
  while (Date.now() < deadline) {
    if (child.exitCode !== null) throw new Error(`the server exited with ${child.exitCode}`);
    try {
      const response = await fetch(`${base}/openapi.json`);
      if (response.status === 200) return await response.json();
    } catch {
      // not listening yet
    }
    await new Promise((resolve) => setTimeout(resolve, 100));
  }
  throw new Error("no /openapi.json within 30 s");
}

const missing = ensureNpmPackage(here, "@apidevtools/swagger-parser");
if (missing) skip(missing);
const { default: SwaggerParser } = await import("@apidevtools/swagger-parser");
const temporary = fs.mkdtempSync(path.join(os.tmpdir(), "grasp-openapi-"));
const port = await freePort();
const child = spawn(args.server, ["--host", "127.0.0.1", "--port", String(port),
  "--db", path.join(temporary, "openapi.db"), "--models", args.model], { stdio: ["ignore", "ignore", "inherit"] });
let status = 1;
try {
  const document = await fetchDocument(child, `http://127.0.0.1:${port}`);
  const operations = Object.values(document.paths).reduce((n, p) => n + Object.keys(p).length, 0);
  await SwaggerParser.validate(structuredClone(document));
  console.log(`valid OpenAPI ${document.openapi}: ${Object.keys(document.paths).length} paths, ` +
    `${operations} operations, ${Object.keys(document.components.schemas).length} schemas`);
  status = 0;
} catch (error) {
  console.log(`INVALID: ${error.message}`);
} finally {
  child.kill("SIGTERM");
  fs.rmSync(temporary, { recursive: true, force: true });
}
process.exit(status);
