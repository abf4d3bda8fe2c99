"""read_annotation and phonemize against the command line, and their errors."""

import pytest

import labial
from conftest import fresh_phonemize


def test_read_annotation_labels_and_mapped(corpus):
    path = corpus / "ann" / "vcv_apa.TextGrid"
    raw = labial.read_annotation(path)
    mapped = labial.read_annotation(path, lang="fr")
    assert [p for _, _, p in raw if p != "_"] == ["a", "p", "a"]
    assert [p for _, _, p in mapped] == [p for _, _, p in raw]
    assert all(a <= b for a, b, _ in raw)
    assert labial.read_annotation(path, tier="phones") == raw


def test_phonemize_equals_the_command(cli):
    text = "Bonjour à tous."
    printed = cli("phonemize", "--lang", "fr", "--text", text).stdout.splitlines()
    phones = fresh_phonemize(text, "fr")
    assert [f"{a:.6f}\t{b:.6f}\t{p}" for a, b, p in phones] == printed
    symbols = [p for _, _, p in phones if p != "_"]
    assert [p for _, _, p in labial.phonemize(text, "fr", pauses=False)] == symbols


@pytest.mark.xfail(strict=True, reason="core/phonetics/phonemize: libespeak-ng carries state from "
                   "one call to the next, so the same text gets other timings on a second call "
                   "in one process (the command line makes one call)")
def test_phonemize_is_reproducible_within_a_process():
    text = "Bonjour à tous."
    assert labial.phonemize(text, "fr") == labial.phonemize(text, "fr")


def test_annotation_errors_carry_the_command_line_message(cli, tmp_path):
    bad = tmp_path / "bad.TextGrid"
    bad.write_text('File type = "ooTextFile"\nObject class = "TextGrid"\n\nxmin = 0\nxmax =\n')
    with pytest.raises(labial.DataError) as error:
        labial.read_annotation(bad)
    result = cli("annotation", "check", bad, check=False)
    assert result.returncode == 1
    # The command prints "labial: error: FILE: PLACE: MESSAGE"; the module raises the same text.
    assert result.stderr.strip() == f"labial: error: {error.value}"
    assert error.value.place.startswith("line ")


def test_unknown_symbol_names_file_and_line(corpus, tmp_path):
    text = (corpus / "ann" / "vcv_apa.TextGrid").read_text()
    bad = tmp_path / "vcv_aqa.TextGrid"
    bad.write_text(text.replace('"p"', '"Qx"'))
    assert labial.read_annotation(bad)  # the labels as written are fine
    with pytest.raises(ValueError, match=r"vcv_aqa.TextGrid: line \d+: unknown symbol 'Qx'"):
        labial.read_annotation(bad, lang="fr")
    with pytest.raises(labial.UsageError):
        labial.phonemize("bonjour", rate=5)
