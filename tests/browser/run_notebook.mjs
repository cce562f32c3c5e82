// Open a notebook in JupyterLab in headless Chromium, run all its cells, wait until the kernel is idle and the
// Rerun viewers have drawn, then print what the page shows as one JSON object (tests/test_notebook_browser.py).
//
// usage: node run_notebook.mjs URL SCREENSHOT.png [TIMEOUT_S]
// URL is JupyterLab's page of the notebook, served with --LabApp.expose_app_in_browser=True (window.jupyterapp).
// CHROMIUM (default /usr/bin/chromium) is the browser binary; CHROMIUM_ARGS adds space-separated flags.
import { chromium } from "playwright-core";

const [url, screenshot, timeoutArg] = process.argv.slice(2);
const timeout = 1000 * Number(timeoutArg ?? 150);
const deadline = Date.now() + timeout;
const left = () => Math.max(1000, deadline - Date.now());

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: (process.env.CHROMIUM_ARGS ?? "").split(" ").filter(Boolean),
});
const result = { console_errors: [], page_errors: [], cells: [], crashed: false, steps: {} };
const t0 = Date.now();
const step = (name) => (result.steps[name] = (Date.now() - t0) / 1000);
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  page.on("console", (msg) => {
    if (msg.type() === "error") result.console_errors.push(msg.text().slice(0, 2000));
  });
  page.on("pageerror", (error) => result.page_errors.push(String(error).slice(0, 2000)));

  await page.goto(url, { timeout: left() });
  await page.waitForFunction(
    () => {
      const panel = window.jupyterapp?.shell?.currentWidget;
      return panel?.content?.widgets?.length > 0 && panel.sessionContext?.session?.kernel?.status === "idle";
    },
    null,
    { timeout: left(), polling: 250 },
  );
  step("kernel idle");
  await page.evaluate(() => window.jupyterapp.commands.execute("notebook:run-all-cells"));
  await page.waitForFunction(
    () => {
      const panel = window.jupyterapp.shell.currentWidget;
      const busy = panel.content.widgets.some((c) => c.model.type === "code" && c.promptNode?.textContent?.includes("*"));
      return !busy && panel.sessionContext.session.kernel.status === "idle";
    },
    null,
    { timeout: left(), polling: 500 },
  );
  step("cells run");

  // each viewer: a canvas whose loader ("Loading Rerun…") is gone, or a crash report
  const viewerCells = () =>
    page.evaluate(() =>
      window.jupyterapp.shell.currentWidget.content.widgets.map((cell, index) => ({
        index,
        type: cell.model.type,
        source: cell.model.sharedModel.getSource(),
        viewers: cell.node.querySelectorAll(".jp-OutputArea canvas").length,
        loading: cell.node.innerText.includes("Loading Rerun"),
        stderr: [...cell.node.querySelectorAll(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']")]
          .map((n) => n.innerText.slice(0, 500)),
      })),
    );
  const crashed = async () =>
    result.console_errors.some((e) => e.includes("Rerun has crashed")) ||
    (await page.evaluate(() => document.body.innerText.includes("Rerun has crashed")));
  for (;;) {
    result.cells = await viewerCells();
    result.crashed = await crashed();
    const waiting = result.cells.some((c) => c.source.includes("show_inline(") && (c.viewers === 0 || c.loading));
    if (result.crashed || !waiting || Date.now() > deadline) break;
    await page.waitForTimeout(500);
  }
  step("viewers loaded");
  // the widget first draws at a default size and then takes the cell's (720 px): wait for that, and take the
  // tallest canvas of the outputs, which is the viewer's
  const tallest = () =>
    page.evaluate(() => {
      const heights = [...document.querySelectorAll(".jp-OutputArea canvas")].map((c) => c.getBoundingClientRect().height);
      return heights.length ? heights.indexOf(Math.max(...heights)) : -1;
    });
  await page
    .waitForFunction(
      () => [...document.querySelectorAll(".jp-OutputArea canvas")].some((c) => c.getBoundingClientRect().height >= 600),
      null,
      { timeout: Math.min(90000, left()), polling: 250 },
    )
    .catch(() => {});
  const viewer = page.locator(".jp-OutputArea canvas").nth(Math.max(0, await tallest()));
  if (!result.crashed && (await viewer.count()) > 0) {
    await viewer.scrollIntoViewIfNeeded({ timeout: left() });
    await page.waitForTimeout(Math.min(8000, left())); // let the viewer ingest the data and draw
    result.crashed = await crashed();
  }
  if (!result.crashed && (await viewer.count()) > 0) {
    await viewer.screenshot({ path: screenshot, timeout: left() });
  } else {
    await page.screenshot({ path: screenshot, timeout: left() }); // what the page shows instead
  }
  result.screenshot = screenshot;
  step("screenshot");
} catch (error) {
  result.error = String(error).slice(0, 2000);
} finally {
  await browser.close();
}
process.stdout.write(JSON.stringify(result));
