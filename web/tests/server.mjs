// A small static server for the built page: 127.0.0.1 only, the right MIME types (wasm
// streaming compilation needs application/wasm), and the COOP/COEP headers that make the page
// cross-origin isolated (which the threaded wasm build needs for SharedArrayBuffer). Used by the
// browser tests and by `npm run serve` (port 8080). `--no-isolation` leaves the headers out, so
// the page falls back to the plain build (the tests compare the two).
//
//   node tests/server.mjs [DIR=dist] [PORT=8080] [--no-isolation]
import { createServer } from 'node:http';
import { readFile, stat } from 'node:fs/promises';
import { extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json',
  '.wasm': 'application/wasm',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.ico': 'image/x-icon',
  '.md': 'text/markdown; charset=utf-8',
  '.obj': 'text/plain; charset=utf-8',
  '.off': 'text/plain; charset=utf-8',
  '.ply': 'application/octet-stream',
  '.stl': 'model/stl',
  '.gltf': 'model/gltf+json',
  '.glb': 'model/gltf-binary',
  '.bin': 'application/octet-stream',
};

const ISOLATION = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
  'Cross-Origin-Resource-Policy': 'same-origin',
};

/**
 * Serves `dir` on 127.0.0.1:`port` (0 picks a free port), cross-origin isolated unless
 * `isolated` is false; resolves with `{ url, close }`.
 */
export function serve(dir, port = 0, { isolated = true } = {}) {
  const headers = isolated ? ISOLATION : {};
  const root = resolve(dir);
  const server = createServer(async (req, res) => {
    try {
      const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
      let file = normalize(join(root, path));
      if (file !== root && !file.startsWith(root + sep)) {
        res.writeHead(403).end('forbidden');
        return;
      }
      if ((await stat(file).catch(() => null))?.isDirectory()) file = join(file, 'index.html');
      const body = await readFile(file);
      res.writeHead(200, {
        'Content-Type': TYPES[extname(file).toLowerCase()] ?? 'application/octet-stream',
        'Cache-Control': 'no-cache',
        ...headers,
      });
      res.end(req.method === 'HEAD' ? undefined : body);
    } catch {
      res.writeHead(404, { 'Content-Type': 'text/plain', ...headers }).end('not found');
    }
  });
  return new Promise((ok, fail) => {
    server.once('error', fail);
    server.listen(port, '127.0.0.1', () => {
      const url = `http://127.0.0.1:${server.address().port}/`;
      ok({ url, close: () => new Promise((done) => server.close(done)) });
    });
  });
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const args = process.argv.slice(2);
  const isolated = !args.includes('--no-isolation');
  const [dir = 'dist', port = '8080'] = args.filter((a) => !a.startsWith('--'));
  const { url } = await serve(dir, Number(port), { isolated });
  console.log(`serving ${resolve(dir)} at ${url} (${isolated ? 'cross-origin isolated' : 'not isolated: plain build'}); Ctrl-C stops`);
}
