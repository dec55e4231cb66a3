"""The report page's inline style sheet and script (see :mod:`.report`)."""

STYLE = """
:root { --ink: #1b1f23; --muted: #5a6470; --rule: #d0d7de; --head: #1f4e79; --band: #f3f6f9; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--ink); background: #fff;
  font: 15px/1.5 "Segoe UI", "Helvetica Neue", Arial, sans-serif; }
header, main, footer { max-width: 1120px; margin: 0 auto; padding: 0 24px; }
header { border-bottom: 3px solid var(--head); padding-top: 20px; padding-bottom: 10px; }
h1 { color: var(--head); font-size: 26px; margin: 0 0 4px; }
h2 { color: var(--head); font-size: 20px; border-bottom: 1px solid var(--rule);
  padding-bottom: 4px; margin: 32px 0 12px; }
.meta { color: var(--muted); margin: 0 0 8px; font-size: 13px; }
nav ol { display: flex; flex-wrap: wrap; gap: 4px 18px; list-style: none; padding: 0;
  margin: 6px 0 0; font-size: 14px; }
nav a, nav a:visited { color: var(--head); text-decoration: none; }
nav a:hover { text-decoration: underline; }
code { font: 12.5px/1.4 "SFMono-Regular", Consolas, "Liberation Mono", monospace; }
table { border-collapse: collapse; margin: 10px 0 18px; font-size: 13.5px; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 0 0 6px; }
th, td { border-bottom: 1px solid var(--rule); padding: 4px 8px; vertical-align: top; }
thead th { background: var(--band); border-bottom: 2px solid var(--head); text-align: left;
  white-space: nowrap; }
tbody tr:nth-child(even) { background: #fafbfc; }
table.wide { font-size: 12.5px; }
table.wide th, table.wide td { padding: 4px 6px; }
td.vec { white-space: nowrap; }
table.glance td { font-weight: 600; text-align: right; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.kv th { text-align: left; color: var(--muted); font-weight: 600; white-space: nowrap; }
section { overflow-x: auto; }
figure { margin: 18px 0 26px; page-break-inside: avoid; }
figure img { display: block; max-width: min(100%, 960px); height: auto;
  border: 1px solid var(--rule); }
figcaption { color: var(--muted); font-size: 13.5px; margin-top: 6px; }
figcaption .file { font-size: 12px; }
figure.missing img { display: none; }
figure.missing::before { content: "figure could not be decoded"; color: #b00020; }
footer { color: var(--muted); font-size: 12.5px; border-top: 1px solid var(--rule);
  margin-top: 40px; padding-top: 10px; padding-bottom: 30px; }
@media print { nav, #viewer { display: none; } h2 { page-break-after: avoid; } }
"""

# marks the figures the browser decoded (and those it could not), once the page has loaded
SCRIPT = """
window.addEventListener("load", function () {
  var imgs = document.querySelectorAll("img[data-figure]"), ok = 0;
  for (var i = 0; i < imgs.length; i++) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) { ok++; }
    else { imgs[i].parentNode.classList.add("missing"); }
  }
  document.body.setAttribute("data-figures", imgs.length);
  document.body.setAttribute("data-figures-decoded", ok);
});
"""
