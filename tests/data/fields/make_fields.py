"""Writes the field files of this folder: the same two faces (plus one vertex row in the .npz
files, as the published extract_mesh.npz stores faces then vertices), as numpy.savez (stored),
numpy.savez_compressed (deflated) and safetensors would write them. Needs only the standard
library: python3 make_fields.py. Read by crate/src/extract/tests.rs and used as fuzz seeds."""
import json
import struct
import zipfile


def npy(shape, vals, descr='<f4'):
    fmt = {'<f4': '<%df', '<f8': '<%dd'}[descr]
    dims = '(%d,)' % shape[0] if len(shape) == 1 else '(%s)' % ', '.join(map(str, shape))
    header = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, dims)
    while (10 + len(header) + 1) % 64:
        header += ' '
    header += '\n'
    return b'\x93NUMPY\x01\x00' + struct.pack('<H', len(header)) + header.encode() + struct.pack(fmt % len(vals), *vals)


arrays = {
    'cdf': npy([3, 1], [0.25, 1.5, 0.0]),
    'dcdf': npy([3, 1], [0.5, 0.125, 0.0], '<f8'),
    'offset': npy([3, 3], [1, 2, 3, 4, 5, 6, 0, 0, 0]),
    'offsetc': npy([3, 3], [-1, -2, -3, -4, -5, -6, 0, 0, 0]),
    'invT': npy([3, 4], [1, 0, 0, 9, 0, 1, 0, 8, 0, 0, 1, 7]),
}
for name, method in [('two_faces_stored.npz', zipfile.ZIP_STORED), ('two_faces_deflated.npz', zipfile.ZIP_DEFLATED)]:
    with zipfile.ZipFile(name, 'w', method) as z:
        for key, data in arrays.items():
            # A fixed time stamp, so the files are the same on every run.
            z.writestr(zipfile.ZipInfo(key + '.npy', date_time=(2026, 12, 22, 0, 0, 0)), data, compress_type=method)

# safetensors: u64 header length, JSON header (padded to 8 bytes), little-endian data.
tensors = {
    'cdf': ('F32', [2], struct.pack('<2f', 0.75, 0.25)),
    'dcdf': ('F64', [2], struct.pack('<2d', 0.5, 0.0)),
    'offset': ('F32', [2, 3], struct.pack('<6f', *[1.0] * 6)),
    'offsetc': ('F32', [2, 3], struct.pack('<6f', *[2.0] * 6)),
}
header, data = {}, b''
for key, (dtype, shape, raw) in tensors.items():
    header[key] = {'dtype': dtype, 'shape': shape, 'data_offsets': [len(data), len(data) + len(raw)]}
    data += raw
text = json.dumps(header, separators=(',', ':')).encode()
text += b' ' * ((8 - len(text) % 8) % 8)
with open('two_faces.safetensors', 'wb') as f:
    f.write(struct.pack('<Q', len(text)) + text + data)
