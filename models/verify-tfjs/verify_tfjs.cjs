// Runs the ORIGINAL TF.js graph model (unpatched JSON + .bin from the npm
// package) with TensorFlow.js on the given frames, so convert.py's ONNX output
// can be compared against the source model (see evaluate.py --tfjs-model-dir).
//
// usage: node verify_tfjs.cjs MODEL_DIR FRAMES.i32 N SIZE OUT.f32 [backend]
//   FRAMES.i32: N * SIZE * SIZE * 3 little-endian int32 (letterboxed RGB)
//   OUT.f32:    N * 6 * 56 little-endian float32
// backend: cpu (default; pure JavaScript reference kernels) or wasm.
'use strict';
const fs = require('fs');
const path = require('path');
const tf = require('@tensorflow/tfjs-core');
require('@tensorflow/tfjs-backend-cpu');
const tfconv = require('@tensorflow/tfjs-converter');

async function main() {
  const [dir, framesPath, nStr, sizeStr, outPath, backend = 'cpu'] = process.argv.slice(2);
  const n = parseInt(nStr, 10);
  const size = parseInt(sizeStr, 10);
  if (backend === 'wasm') require('@tensorflow/tfjs-backend-wasm');
  await tf.setBackend(backend);
  await tf.ready();

  const modelJson = JSON.parse(fs.readFileSync(path.join(dir, 'movenet-multipose.json'), 'utf8'));
  const specs = [];
  const bufs = [];
  for (const group of modelJson.weightsManifest) {
    specs.push(...group.weights);
    for (const p of group.paths) bufs.push(fs.readFileSync(path.join(dir, p)));
  }
  const all = Buffer.concat(bufs);
  const weightData = all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength);
  const model = await tfconv.loadGraphModel(tf.io.fromMemory({
    modelTopology: modelJson.modelTopology,
    weightSpecs: specs,
    weightData,
  }));

  const raw = fs.readFileSync(framesPath);
  const frames = new Int32Array(raw.buffer, raw.byteOffset, raw.byteLength / 4);
  const per = size * size * 3;
  if (frames.length !== n * per) throw new Error(`expected ${n * per} int32, got ${frames.length}`);
  const out = new Float32Array(n * 6 * 56);
  for (let i = 0; i < n; i++) {
    const x = tf.tensor(frames.subarray(i * per, (i + 1) * per), [1, size, size, 3], 'int32');
    const y = model.execute(x);
    out.set(await y.data(), i * 6 * 56);
    tf.dispose([x, y]);
  }
  fs.writeFileSync(outPath, Buffer.from(out.buffer));
  console.log(`[verify_tfjs] ${n} frames through the TF.js model (${tf.getBackend()} backend, tfjs ${tf.version_core})`);
}

main().catch((e) => { console.error(e); process.exit(1); });
