// A test's npm dependency, installed once from its folder's package-lock.json (`npm ci`), or the
// reason it cannot be: the caller skips with it. Node's own modules only.
import { spawnSync } from "node:child_process";
import fs from "node:fs";
import path from "node:path";

function installedVersion(dir, name) {
  try {
    return JSON.parse(fs.readFileSync(path.join(dir, "node_modules", name, "package.json"))).version;
  } catch {
    return null;
  }
}

// Returns null once `name` at the locked version is in dir/node_modules, else why it is not.
export function ensureNpmPackage(dir, name) {
  const lock = JSON.parse(fs.readFileSync(path.join(dir, "package-lock.json")));
  const wanted = lock.packages[`node_modules/${name}`].version;
  if (installedVersion(dir, name) === wanted) return null;
  console.log(`Installing ${name} ${wanted} from npm into ${path.join(dir, "node_modules")} ` +
    "(once; later runs reuse it)…");
  const npm = spawnSync("npm", ["ci", "--no-audit", "--no-fund"], { cwd: dir, encoding: "utf8", timeout: 240_000 });
  if (npm.error && npm.error.code === "ENOENT") return "npm is not installed (Debian package npm)";
  if (npm.status !== 0 || installedVersion(dir, name) !== wanted) {
    const tail = `${npm.stdout || ""}${npm.stderr || ""}`.trim().split("\n").slice(-8).join("\n");
    return `\`npm ci\` in ${dir} could not install ${name} ${wanted} ` +
      `(no route to the npm registry?):\n${tail || npm.error}`;
  }
  return null;
}
