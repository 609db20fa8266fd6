// The web page of camdepthd as a user drives it, in headless Chromium (Debian's, through
// playwright-core): load the page, pick an image, enter its intrinsics, predict, and check what is
// drawn: the depth canvas is not blank and is the colour map of the map the daemon returns for
// that image and those intrinsics, the scale bar is labelled in metres, the point cloud is drawn,
// and the downloads are an EXR, a PNG and a PLY. Keeps a screenshot.
// usage: node viewer_test.mjs URL IMAGE FX FY CX CY OUT_DIR
import {chromium} from "playwright-core";
import fs from "node:fs";
import path from "node:path";

const [url, imagePath, fx, fy, cx, cy, outDir] = process.argv.slice(2);
const chromiumPath = process.env.CHROMIUM || "/usr/bin/chromium";

function check(condition, message) {
  if (!condition) throw new Error(message);
}

// What the daemon answers for the image directly, through the same protocol the page speaks.
async function referenceInverseDepth(bytes, k) {
  const header = new TextEncoder().encode(JSON.stringify({
    inputs: [{name: "image", datatype: "BYTES", shape: [1], parameters: {binary_data_size: 4 + bytes.length}},
             {name: "intrinsics", datatype: "FP32", shape: [1, 4], parameters: {binary_data_size: 16}}],
    outputs: [{name: "inverse_depth", parameters: {binary_data: true}}]}));
  const length = Buffer.alloc(4);
  length.writeUInt32LE(bytes.length);
  const body = Buffer.concat([header, length, bytes, Buffer.from(new Float32Array(k).buffer)]);
  const r = await fetch(new URL("/v2/models/camdepth/infer", url), {method: "POST", body, headers: {
    "Content-Type": "application/octet-stream", "Inference-Header-Content-Length": String(header.length)}});
  check(r.ok, `the reference request failed: ${r.status}`);
  const data = new Uint8Array(await r.arrayBuffer());
  const n = +r.headers.get("Inference-Header-Content-Length");
  return new Float32Array(data.slice(n).buffer);
}

const browser = await chromium.launch({
  executablePath: chromiumPath,
  headless: true,
  // root has no user namespace sandbox here; WebGL on the CPU (SwiftShader) as on a server.
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
});
try {
  const page = await browser.newPage({viewport: {width: 1400, height: 1300}, acceptDownloads: true});
  const problems = [];
  page.on("pageerror", (e) => problems.push(e.message));
  page.on("console", (m) => { if (m.type() === "error") problems.push(m.text()); });
  await page.goto(url);
  await page.waitForFunction(() => !document.getElementById("model").textContent.includes("connecting"));
  check(!(await page.textContent("#model")).includes("does not answer"), "the page cannot reach /v1/model");

  await page.setInputFiles("#file", imagePath);
  await page.waitForFunction(() => !document.getElementById("predict").disabled);
  for (const [id, v] of [["fx", fx], ["fy", fy], ["cx", cx], ["cy", cy]]) await page.fill("#" + id, v);
  await page.click("#predict");
  await page.waitForFunction(() => window.camdepthViewer.state.result !== null ||
                                   document.getElementById("status").className === "error",
                             null, {timeout: 120000});
  const status = await page.textContent("#status");
  check((await page.getAttribute("#status", "class")) !== "error", "the page reports: " + status);

  // The depth canvas: not blank, and every pixel the colour of the returned map's depth.
  const drawn = await page.evaluate(() => {
    const v = window.camdepthViewer, c = document.getElementById("depth");
    const px = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    const inv = v.state.result.inverse_depth.values;
    let mismatches = 0, sum = 0, sumSq = 0;
    for (let i = 0; i < inv.length; ++i) {
      const want = v.depthColour(inv[i] > 0 ? 1 / inv[i] : 0, v.state.range);
      for (let ch = 0; ch < 3; ++ch) {
        if (Math.abs(px[4 * i + ch] - want[ch]) > 1) ++mismatches;
        sum += px[4 * i + ch];
        sumSq += px[4 * i + ch] * px[4 * i + ch];
      }
    }
    const n = inv.length * 3, mean = sum / n;
    return {width: c.width, height: c.height, mismatches, stddev: Math.sqrt(sumSq / n - mean * mean),
            inverse: Array.from(inv), points: v.cloud.points(), range: v.state.range,
            scale: document.getElementById("scale").getContext("2d")
              .getImageData(0, 0, 16, 256).data.some((x, i) => i % 4 !== 3 && x > 0)};
  });
  check(drawn.stddev > 20, `the depth canvas is blank (pixel standard deviation ${drawn.stddev})`);
  check(drawn.mismatches === 0, `${drawn.mismatches} depth pixel channels are not the returned map's colour`);
  check(drawn.scale, "the scale bar is empty");
  check(status.includes(" m (2nd"), "the status gives no depth range in metres: " + status);

  const k = [fx, fy, cx, cy].map(Number);
  const reference = await referenceInverseDepth(fs.readFileSync(imagePath), k);
  check(reference.length === drawn.inverse.length, "the page's map has another size than the daemon's");
  let worst = 0;
  for (let i = 0; i < reference.length; ++i) worst = Math.max(worst, Math.abs(reference[i] - drawn.inverse[i]));
  check(worst < 1e-6, `the page's map differs from the daemon's by ${worst} 1/m`);

  // The point cloud: points, and a canvas that is not only the background.
  check(drawn.points > 1000, `only ${drawn.points} points`);
  const cloudDrawn = await page.evaluate(() => {
    const c = document.getElementById("cloud"), gl = c.getContext("webgl");
    const px = new Uint8Array(c.width * c.height * 4);
    gl.readPixels(0, 0, c.width, c.height, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let lit = 0;
    for (let i = 0; i < px.length; i += 4) if (px[i] + px[i + 1] + px[i + 2] > 3 * 40) ++lit;
    return lit;
  });
  check(cloudDrawn > 1000, `the point cloud canvas shows ${cloudDrawn} lit pixels`);
  // Dragging rotates it: another picture.
  const before = await page.locator("#cloud").screenshot();
  const box = await page.locator("#cloud").boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 120, box.y + box.height / 2 + 30, {steps: 5});
  await page.mouse.up();
  check(!before.equals(await page.locator("#cloud").screenshot()), "dragging does not rotate the cloud");

  // Downloads: the files /v1/predict gives.
  for (const [button, name, magic] of [["#get-exr", "depth.exr", Buffer.from([0x76, 0x2f, 0x31, 0x01])],
                                       ["#get-png", "depth.png", Buffer.from([0x89, 0x50, 0x4e, 0x47])],
                                       ["#get-ply", "points.ply", Buffer.from("ply\n")]]) {
    const [download] = await Promise.all([page.waitForEvent("download"), page.click(button)]);
    check(download.suggestedFilename() === name, `${button} saved ${download.suggestedFilename()}`);
    const file = path.join(outDir, name);
    await download.saveAs(file);
    const bytes = fs.readFileSync(file);
    check(bytes.subarray(0, magic.length).equals(magic), `${name} is not what its name says`);
  }

  check(problems.length === 0, "the page logged errors: " + problems.join("; "));
  await page.screenshot({path: path.join(outDir, "viewer.png"), fullPage: true});
  console.log(`viewer ok: ${drawn.width}x${drawn.height} depth ${drawn.range.near.toFixed(2)}-` +
              `${drawn.range.far.toFixed(2)} m, ${drawn.points} points; screenshot ${path.join(outDir, "viewer.png")}`);
} finally {
  await browser.close();
}
