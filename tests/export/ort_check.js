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

// Transformers (SKYSEPOT): groups of scenes of N aircraft (5, 20, 80), tokens and mask in,
// the action per aircraft compared; one model for every N.
async function checkTokens(model, buf, bound, batch) {
  const session = await ort.InferenceSession.create(model);
  const groups = buf.readUInt32LE(8);
  let at = 12, worst = 0;
  const said = [];
  for (let g = 0; g < groups; ++g) {
    const scenes = buf.readUInt32LE(at), n = buf.readUInt32LE(at + 4);
    at += 8;
    const take = count => {
      const a = new Float32Array(buf.buffer.slice(buf.byteOffset + at, buf.byteOffset + at + 4 * count));
      at += 4 * count;
      return a;
    };
    const tokens = take(scenes * n * 8), mask = take(scenes * n), want = take(scenes * n * 2);
    let groupWorst = 0;
    const step = batch || scenes;
    for (let s0 = 0; s0 < scenes; s0 += step) {
      const k = Math.min(step, scenes - s0);
      const m = Uint8Array.from(mask.subarray(s0 * n, (s0 + k) * n), v => (v ? 1 : 0));
      const out = await session.run({
        tokens: new ort.Tensor("float32", tokens.slice(s0 * n * 8, (s0 + k) * n * 8), [k, n, 8]),
        mask: new ort.Tensor("bool", m, [k, n]),
      });
      if (out.action.dims.join() !== [k, n, 2].join()) throw new Error(`action dims ${out.action.dims}`);
      for (let i = 0; i < k * n * 2; ++i) {
        const d = Math.abs(out.action.data[i] - want[s0 * n * 2 + i]);
        if (!(d <= groupWorst)) groupWorst = Number.isNaN(d) ? Infinity : d;
      }
    }
    worst = Math.max(worst, groupWorst);
    said.push(`N = ${n}: ${scenes} scenes, ${scenes * n} aircraft, ${groupWorst.toExponential(2)}`);
  }
  console.log(`ort_check: ${model}: one model, batches of ${batch || "all"} scenes; largest ` +
              `difference of the action to LibTorch: ${said.join("; ")} (bound ${bound})`);
  if (!(worst <= bound)) process.exit(1);
}

async function main() {
  const [model, boundArg, batchArg] = process.argv.slice(2);
  const bound = boundArg ? Number(boundArg) : 1e-5;
  const buf = fs.readFileSync(model + ".check.bin");
  if (buf.toString("latin1", 0, 8) === "SKYSEPOT") return checkTokens(model, buf, bound, batchArg ? Number(batchArg) : 0);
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
