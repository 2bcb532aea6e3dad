// ONNX Runtime (onnxruntime-node, CPU) timing the exports of `bbc bench runtime` — the peer
// the runtime's engines are measured against (BENCHMARKS.md), never a dependency.
//   node ort_peer.js <scratch folder> <threads> <repeats> <h>x<w> [<h>x<w> ...]
// Prints JSON rows {config, height, width, padded, latency_ms, version} for every
// <scratch>/<config>/model.onnx, inputs padded to <scratch>/<config>/stride as the runtime pads.
const fs = require('fs');
const path = require('path');
const ort = require('onnxruntime-node');

async function main() {
  const [scratch, threads, repeats, ...sizes] = process.argv.slice(2);
  const rows = [];
  for (const config of fs.readdirSync(scratch).sort()) {
    const model = path.join(scratch, config, 'model.onnx');
    if (!fs.existsSync(model)) continue;
    // The runtime pads every input to the model's stride (Predictor::Predict): so does the peer.
    const strideFile = path.join(scratch, config, 'stride');
    const stride = fs.existsSync(strideFile) ? Number(fs.readFileSync(strideFile, 'utf8')) : 1;
    const session = await ort.InferenceSession.create(model, {
      intraOpNumThreads: Number(threads), interOpNumThreads: 1, graphOptimizationLevel: 'all', executionMode: 'sequential'});
    for (const size of sizes) {
      const [height, width] = size.split('x').map(Number);
      const h = Math.ceil(height / stride) * stride, w = Math.ceil(width / stride) * stride;
      const feeds = {};
      for (const name of session.inputNames) {
        const data = new Float32Array(h * w);
        for (let i = 0; i < h * w; ++i) data[i] = name === 'image' ? (i * 37) % 255 : (i % 23 === 0 ? 1.5 : 0);
        feeds[name] = new ort.Tensor('float32', data, [1, 1, h, w]);
      }
      await session.run(feeds);  // warm-up
      const times = [];
      for (let r = 0; r < Number(repeats); ++r) {
        const t = process.hrtime.bigint();
        await session.run(feeds);
        times.push(Number(process.hrtime.bigint() - t) / 1e6);
      }
      times.sort((a, b) => a - b);
      rows.push({config, height, width, padded: `${h}x${w}`, latency_ms: times[Math.floor(times.length / 2)],
                 version: require('onnxruntime-node/package.json').version});
    }
  }
  process.stdout.write(JSON.stringify(rows));
}
main().catch((e) => { process.stderr.write(String(e) + '\n'); process.exit(1); });
