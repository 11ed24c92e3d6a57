// node shot.mjs CHROMIUM URL OUT.png WAIT_S: open URL, wait WAIT_S seconds (the app loads, the
// player seeks and the 3D panel draws), write a 1600x900 screenshot.
import puppeteer from "puppeteer-core";

const [chromium, url, out, waitS] = process.argv.slice(2);
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ["--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1600,900"],
});
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1600, height: 900 });
  page.on("pageerror", (e) => console.error(`page error: ${process.env.SHOT_DEBUG ? e.stack : e.message}`));
  page.on("console", async (m) => {
    if (!process.env.SHOT_DEBUG) return;
    const args = await Promise.all(m.args().map((a) => a.jsonValue().catch(() => "?")));
    console.error(`console: ${args.map((a) => (typeof a === "string" ? a : JSON.stringify(a))).join(" ")}`);
  });
  page.on("requestfailed", (r) => console.error(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  await page.goto(url, { waitUntil: "networkidle2", timeout: 120000 });
  await new Promise((resolve) => setTimeout(resolve, Number(waitS) * 1000));
  await page.screenshot({ path: out });
} finally {
  await browser.close();
}
