// Runs an exported skysep policy in ONNX Runtime (npm onnxruntime-node, CPU) on the
// observations recorded beside it (skysep export --check-rows N: OUT.check.bin) and compares
// every output with LibTorch's. Prints the largest differences; exits 1 over the bound, 77
// when onnxruntime-node is not installed.
//   node ort_check.js POLICY.onnx [BOUND=1e-5] [BATCH=...]
"use strict";
const fs = require("fs");
let ort;
try {
  ort = require("onnxruntime-node");
} catch (e) {
  console.log("SKIP: onnxruntime-node is not installed (deploy/install-deps.sh --test installs it)");
  process.exit(77);
}

async function main() {
  const [model, boundArg, batchArg] = process.argv.slice(2);
  const bound = boundArg ? Number(boundArg) : 1e-5;
  const buf = fs.readFileSync(model + ".check.bin");
  if (buf.toString("latin1", 0, 8) !== "SKYSEPOX") throw new Error("not a skysep check file");
  const rows = buf.readUInt32LE(8), dim = buf.readUInt32LE(12);
  const floats = new Float32Array(buf.buffer.slice(buf.byteOffset + 16, buf.byteOffset + buf.length));
  const obs = floats.subarray(0, rows * dim);
  const want = floats.subarray(rows * dim);  // rows x 6: action, mu, log_std
  if (want.length !== rows * 6) throw new Error(`check file of ${rows} rows holds ${want.length} outputs`);
  const session = await ort.InferenceSession.create(model);
  // The batch is a dynamic dimension: run it in pieces of different sizes.
  const batch = batchArg ? Number(batchArg) : rows;
  const worst = { action: 0, mu: 0, log_std: 0 };
  for (let at = 0; at < rows; at += batch) {
    const n = Math.min(batch, rows - at);
    const input = new ort.Tensor("float32", obs.slice(at * dim, (at + n) * dim), [n, dim]);
    const out = await session.run({ observation: input });
    ["action", "mu", "log_std"].forEach((name, k) => {
      const got = out[name];
      if (got.dims[0] !== n || got.dims[1] !== 2) throw new Error(`${name}: dims ${got.dims}`);
      for (let r = 0; r < n; ++r) {
        for (let c = 0; c < 2; ++c) {
          const d = Math.abs(got.data[r * 2 + c] - want[(at + r) * 6 + 2 * k + c]);
          if (!(d <= worst[name])) worst[name] = Number.isNaN(d) ? Infinity : d;
        }
      }
    });
  }
  console.log(`ort_check: ${model}: ${rows} observations of ${dim} values, batches of ${batch}; ` +
              `largest difference to LibTorch: action ${worst.action.toExponential(2)}, ` +
              `mu ${worst.mu.toExponential(2)}, log_std ${worst.log_std.toExponential(2)} (bound ${bound})`);
  if (Object.values(worst).some(v => !(v <= bound))) process.exit(1);
}
main().catch(e => { console.log("FAIL: " + e.message); process.exit(1); });
