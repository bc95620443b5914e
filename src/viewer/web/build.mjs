// node build.mjs OUTDIR: writes OUTDIR/viewer.js (one minified IIFE: three, OrbitControls, uPlot
// and src/) and OUTDIR/viewer.css (src/style.css with uPlot's CSS), which motopt view inlines
// into its page as <style>…</style> and <script>…</script>.
import * as esbuild from 'esbuild';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = process.argv[2];
if (!out || process.argv.length > 3) {
  console.error('usage: node build.mjs OUTDIR');
  process.exit(2);
}
mkdirSync(out, { recursive: true });

const result = await esbuild.build({
  entryPoints: [join(here, 'src', 'main.js')],
  bundle: true, format: 'iife', minify: true, target: 'es2020', platform: 'browser',
  outdir: resolve(out), entryNames: 'viewer', write: false, legalComments: 'eof',
  logLevel: 'warning', absWorkingDir: here,
});

// Inside an HTML <script>/<style> element, "</script" / "</style" would end it: write it as
// "<\/script" (the same string or regex to JS) and "<\2f style" (the same to CSS). "<!--" could
// start the script-data escape states; esbuild's output has none, and the build fails if it had.
function htmlSafe(text, tag, kind) {
  let s = text.replace(new RegExp(`</(${tag})`, 'gi'), kind === 'js' ? '<\\/$1' : '<\\2f $1');
  const left = [new RegExp(`</${tag}`, 'i'), /<!--/].filter((re) => re.test(s));
  if (left.length) throw new Error(`build.mjs: ${kind} bundle still contains ${left.join(', ')}`);
  return s;
}

for (const f of result.outputFiles) {
  const kind = f.path.endsWith('.css') ? 'css' : 'js';
  const text = htmlSafe(f.text, kind === 'css' ? 'style' : 'script', kind);
  writeFileSync(f.path, text);
  console.log(`wrote ${f.path} (${Buffer.byteLength(text)} bytes)`);
}
