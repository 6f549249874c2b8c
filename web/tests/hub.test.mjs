// The rules of the checkpoint download that need no browser (node alone, milliseconds): the
// SHA-256 in an ETag as crate/src/cli/weights/hub.rs reads it (the same cases as its
// `etags_and_origins` test), the LFS pointer, Content-Range, the hub URLs under an endpoint, and
// whether a device can hold the released networks (src/nets.js: deviceFit, cpuFit), and which
// ODE sampler a backend runs (samplerFor).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  contentRangeStart, contentRangeTotal, formatBytes, isHubUrl, parsePointer, releasedCheckpoints, resolveUrl, sha256OfEtag,
} from '../src/hub.js';
import { RELEASED_NEEDS, RELEASED_NEEDS_F16_WEIGHTS, WORKING_BYTES, cpuFit, deviceFit, samplerFor } from '../src/nets.js';

test('the sampler: the published dopri5 unless asked otherwise, Heun with a notice on WebGPU', () => {
  assert.deepEqual(samplerFor('ndarray'), { name: 'dopri5', steps: null, published: true, notice: null });
  const gpu = samplerFor('wgpu');
  assert.deepEqual({ ...gpu, notice: null }, { name: 'heun', steps: 25, published: false, notice: null });
  assert.match(gpu.notice, /dopri5.*WebGPU.*heun with 25 fixed steps/);
  assert.equal(samplerFor('wgpu', { steps: 40 }).steps, 40);
  assert.deepEqual(samplerFor('wgpu', { sampler: 'euler', steps: 3 }), { name: 'euler', steps: 3, published: false, notice: null });
  assert.deepEqual(samplerFor('ndarray', { sampler: 'dopri5', steps: 9 }), { name: 'dopri5', steps: null, published: true, notice: null });
});

test('the SHA-256 of an ETag: strong or weak, any case; a git SHA-1 has none', () => {
  const sha = 'a'.repeat(64);
  assert.equal(sha256OfEtag(`"${sha}"`), sha);
  assert.equal(sha256OfEtag(`W/"${sha.toUpperCase()}"`), sha);
  assert.equal(sha256OfEtag(' "' + sha + '" '), sha);
  assert.equal(sha256OfEtag('"0123456789abcdef0123456789abcdef01234567"'), null);
  assert.equal(sha256OfEtag(`"${'g'.repeat(64)}"`), null);
  assert.equal(sha256OfEtag(null), null);
});

test('an LFS pointer gives the SHA-256 and the size; other text gives nothing', () => {
  const sha = 'b'.repeat(64);
  assert.deepEqual(parsePointer(`version https://git-lfs.github.com/spec/v1\noid sha256:${sha}\nsize 4097499360\n`), { sha256: sha, size: 4097499360 });
  assert.deepEqual(parsePointer(`oid sha256:${sha.toUpperCase()}\n`), { sha256: sha, size: null });
  assert.equal(parsePointer('{"model": "not a pointer"}'), null);
  assert.equal(parsePointer(`oid sha1:${'c'.repeat(40)}\nsize 3\n`), null);
});

test('Content-Range: the first byte and the total', () => {
  assert.equal(contentRangeStart('bytes 100-199/1000'), 100);
  assert.equal(contentRangeTotal('bytes 100-199/1000'), 1000);
  assert.equal(contentRangeTotal('bytes 0-0/*'), null);
  assert.equal(contentRangeStart(null), null);
  assert.equal(contentRangeTotal(null), null);
});

test('the released checkpoints under an endpoint, trimmed as HF_ENDPOINT is; hub URLs are told apart', () => {
  assert.deepEqual(releasedCheckpoints(), {
    vae: { url: 'https://huggingface.co/microsoft/SQuadGen/resolve/main/ckpts/sqvae_geomae.safetensors' },
    sit: { url: 'https://huggingface.co/microsoft/SQuadGen/resolve/main/ckpts/sqdiffuse.safetensors' },
  });
  assert.equal(resolveUrl('ckpts/x', ' http://127.0.0.1:9/ '), 'http://127.0.0.1:9/microsoft/SQuadGen/resolve/main/ckpts/x');
  assert.equal(resolveUrl('ckpts/x', ''), 'https://huggingface.co/microsoft/SQuadGen/resolve/main/ckpts/x');
  assert.equal(isHubUrl('https://hf-mirror.com/microsoft/SQuadGen/resolve/main/ckpts/sqdiffuse.safetensors'), true);
  assert.equal(isHubUrl('http://127.0.0.1:8080/test-ckpt/sqdiffuse_weights.safetensors'), false);
  assert.equal(formatBytes(4_097_499_360), '4.10 GB');
  assert.equal(formatBytes(31_850_496), '31.9 MB');
});

test('whether a device holds the released networks: buffer limits, device memory, wasm32', () => {
  const roomy = { maxBufferSize: 2 ** 31, maxStorageBufferBindingSize: 2 ** 30 };
  assert.equal(deviceFit(RELEASED_NEEDS, roomy, 8), null);
  assert.equal(deviceFit(RELEASED_NEEDS, roomy, undefined), null, 'no deviceMemory: nothing to weigh against');
  // WebGPU's default limits (128 MiB binding, 256 MiB buffer) hold the largest tensor.
  assert.equal(deviceFit(RELEASED_NEEDS, { maxBufferSize: 2 ** 28, maxStorageBufferBindingSize: 2 ** 27 }, 8), null);
  assert.match(deviceFit(RELEASED_NEEDS, { ...roomy, maxStorageBufferBindingSize: 2 ** 24 }, 8),
    /^the largest tensor \(31\.9 MB\) exceeds this adapter's maxStorageBufferBindingSize \(16\.8 MB\)$/);
  assert.match(deviceFit(RELEASED_NEEDS, { ...roomy, maxBufferSize: 2 ** 24 }, 8), /maxBufferSize \(16\.8 MB\)$/);
  assert.match(deviceFit(RELEASED_NEEDS, roomy, 4), /^4\.10 GB of weights and about 1\.07 GB of working memory exceed this device's 4 GiB of memory/);
  assert.match(cpuFit(RELEASED_NEEDS), /exceed the 4 GiB a wasm32 module can address$/);
  // With f16 weight matrices (adapters with shader-f16) a 4 GiB device holds them.
  assert.equal(deviceFit(RELEASED_NEEDS_F16_WEIGHTS, roomy, 4), null);
  assert.match(deviceFit(RELEASED_NEEDS_F16_WEIGHTS, roomy, 2), /^2\.05 GB of weights and about 1\.07 GB of working memory exceed this device's 2 GiB/);
  // The reduced fixtures' size (5 MB) fits the CPU.
  assert.equal(cpuFit({ weights: 5e6, largestTensor: 262_144 }), null);
  assert.equal(cpuFit({ weights: 2 ** 32 - WORKING_BYTES, largestTensor: 1 }), null);
});
