"""The Python side of bench/python: synthesise every sentence of a file with labial.Synthesizer
and print the loop's CPU time. Run by python_bench (its C++ twin), which compares the two.

    synthesis_loop.py REFSET SENTENCES

SENTENCES: "start end phone" lines, a blank line between sentences (times exact, %.17g).
Prints "cpu_s <seconds> frames <n> checksum <sum of LA over every frame> cold_cpu_s <seconds>":
the loop is run twice: the second pass is the goal's figure, the first (cold_cpu_s) includes
whatever a fresh process pays once. The C++ twin (python_bench --loop) does the same.
"""

import sys
import time

import labial


def read_sentences(path):
    sentences, current = [], []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if not fields:
                if current:
                    sentences.append(current)
                current = []
                continue
            current.append((float(fields[0]), float(fields[1]), fields[2]))
    if current:
        sentences.append(current)
    return sentences


def main():
    refset_path, sentences_path = sys.argv[1], sys.argv[2]
    synthesizer = labial.Synthesizer(labial.ReferenceSet(refset_path))
    sentences = read_sentences(sentences_path)
    cold, (cpu, frames, checksum) = loop(synthesizer, sentences)[0], loop(synthesizer, sentences)
    print(f"cpu_s {cpu:.6f} frames {frames} checksum {checksum:.17g} cold_cpu_s {cold:.6f}")


def loop(synthesizer, sentences):
    frames, checksum = 0, 0.0
    start = time.process_time()
    for phones in sentences:
        trajectory = synthesizer.synthesize(phones)
        frames += len(trajectory["LA"])
        checksum += trajectory["LA"].sum()
    return time.process_time() - start, frames, checksum


if __name__ == "__main__":
    main()
