// node dev/make_page.mjs DATA.json OUT.html [BUILDDIR]: writes the page as motopt view does
// (src/viewer/README.md): viewer.css in <style>, MOTOPT_VIEW in a <script>, viewer.js last in
// <body>. For developing the page without the C++ side; BUILDDIR defaults to a fresh build.
import { readFileSync, writeFileSync, mkdtempSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { dirname, join } from 'node:path';
import { tmpdir } from 'node:os';
import { fileURLToPath } from 'node:url';

const [data, out, built] = process.argv.slice(2);
if (!data || !out) { console.error('usage: node dev/make_page.mjs DATA.json OUT.html [BUILDDIR]'); process.exit(2); }
let dir = built;
if (!dir) {
  dir = mkdtempSync(join(tmpdir(), 'motopt-view-'));
  execFileSync(process.execPath, [join(dirname(fileURLToPath(import.meta.url)), '..', 'build.mjs'), dir], { stdio: 'inherit' });
}
const view = JSON.parse(readFileSync(data, 'utf8'));
// JSON inside <script>: "<" as \u003c keeps "</script" and "<!--" out of it.
const json = JSON.stringify(view).replace(/</g, '\\u003c');
const page = `<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>motopt view</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>${readFileSync(join(dir, 'viewer.css'), 'utf8')}</style>
</head><body>
<script>window.MOTOPT_VIEW = ${json};</script>
<script>${readFileSync(join(dir, 'viewer.js'), 'utf8')}</script>
</body></html>
`;
writeFileSync(out, page);
console.log(`wrote ${out} (${page.length} bytes)`);
