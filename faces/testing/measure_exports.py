# The goals of the face exports on the files measure_exports.sh wrote: the lowest Pearson r over
# the sentences of jawOpen (ARKit CSV), open_jaw (FAP 3) and the glTF JA weight with JA, and the
# Rhubarb cue at the centre of every bilabial of the annotations.
#   python3 measure_exports.py CORPUS_DIR OUT_DIR
import csv
import glob
import json
import math
import os
import re
import struct
import sys

corpus, out = sys.argv[1:3]


def pearson(a, b):
    n = len(a)
    ma, mb = sum(a) / n, sum(b) / n
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / math.sqrt(
        sum((x - ma) ** 2 for x in a) * sum((y - mb) ** 2 for y in b))


def glb_weights(path, name):
    data = open(path, 'rb').read()
    json_length = struct.unpack_from('<I', data, 12)[0]
    gltf = json.loads(data[20:20 + json_length])
    binary = data[20 + json_length + 8:]
    names = gltf['meshes'][0]['extras']['targetNames']
    accessor = gltf['accessors'][gltf['animations'][0]['samplers'][0]['output']]
    view = gltf['bufferViews'][accessor['bufferView']]
    values = struct.unpack_from('<%df' % accessor['count'], binary, view.get('byteOffset', 0))
    k = len(names)
    return [values[i * k + names.index(name)] for i in range(accessor['count'] // k)]


def textgrid_intervals(path):
    text = open(path).read()
    return [(float(a), float(b), label) for a, b, label in re.findall(
        r'xmin = ([\d.e-]+)\s*\n\s*xmax = ([\d.e-]+)\s*\n\s*text = "([^"]*)"', text)]


ids = sorted(os.path.basename(p)[:-4] for p in glob.glob(os.path.join(out, '*.fap')))
worst = {'jawOpen': 1.0, 'open_jaw (FAP 3)': 1.0, 'glTF JA weight': 1.0}
bilabials = on_a = 0
for id_ in ids:
    path = lambda suffix: os.path.join(out, id_ + suffix)
    ja = [float(r['JA']) for r in csv.DictReader(open(path('.csv')))]
    jaw_open = [float(r['JawOpen']) for r in csv.DictReader(open(path('_arkit.csv')))]
    lines = open(path('.fap')).read().split('\n')
    set_faps = [i + 1 for i, bit in enumerate(lines[1].split()) if bit == '1']
    open_jaw = [float(lines[2 + 2 * f].split()[1 + set_faps.index(3)]) for f in range(len(ja))]
    for key, values in (('jawOpen', jaw_open), ('open_jaw (FAP 3)', open_jaw),
                        ('glTF JA weight', glb_weights(path('.glb'), 'JA'))):
        worst[key] = min(worst[key], pearson(values, ja))
    cues = json.load(open(path('_cues.json')))['mouthCues']
    for start, end, label in textgrid_intervals(os.path.join(corpus, 'ann', id_ + '.TextGrid')):
        if label in ('p', 'b', 'm'):
            bilabials += 1
            centre = 0.5 * (start + end)
            on_a += [c['value'] for c in cues if c['start'] <= centre < c['end']] == ['A']
print('sentences: %d' % len(ids))
for key, r in worst.items():
    print('lowest r with JA, %s: %.6f' % (key, r))
print('bilabials on cue A: %d of %d' % (on_a, bilabials))
