# Standard German phoneme inventory, German SAMPA (as used by EMU and BAS) is canonical.
# Fields as in fr.yaml. Long vowels are separate phonemes (i: vs I); diphthongs aI aU OY carry the
# features of their onset; affricates pf ts tS are single phonemes.
language: de
name: German (SAMPA)
phonemes:
  # Vowels
  - {symbol: "i:", ipa: "iː", class: vowel, height: close, backness: front, rounding: unrounded, duration_ms: 110,
     prior: {LA: low, PR: low, ST: high, JA: low}}
  - {symbol: I, ipa: "ɪ", class: vowel, height: near_close, backness: front, rounding: unrounded, duration_ms: 65,
     prior: {LA: low, PR: low, ST: high, JA: low}}
  - {symbol: "e:", ipa: "eː", class: vowel, height: close_mid, backness: front, rounding: unrounded, duration_ms: 115,
     prior: {LA: mid, PR: low, ST: high, JA: low}}
  - {symbol: E, ipa: "ɛ", class: vowel, height: open_mid, backness: front, rounding: unrounded, duration_ms: 75,
     prior: {LA: mid, PR: low, ST: high, JA: mid}}
  - {symbol: "E:", ipa: "ɛː", class: vowel, height: open_mid, backness: front, rounding: unrounded, duration_ms: 120,
     prior: {LA: mid, PR: low, ST: high, JA: mid}}
  - {symbol: a, ipa: "a", class: vowel, height: open, backness: central, rounding: unrounded, duration_ms: 75,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: "a:", ipa: "aː", class: vowel, height: open, backness: central, rounding: unrounded, duration_ms: 125,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: O, ipa: "ɔ", class: vowel, height: open_mid, backness: back, rounding: rounded, duration_ms: 75,
     prior: {LA: mid, PR: high, ST: low, JA: mid}}
  - {symbol: "o:", ipa: "oː", class: vowel, height: close_mid, backness: back, rounding: rounded, duration_ms: 115,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: U, ipa: "ʊ", class: vowel, height: near_close, backness: back, rounding: rounded, duration_ms: 65,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: "u:", ipa: "uː", class: vowel, height: close, backness: back, rounding: rounded, duration_ms: 110,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: Y, ipa: "ʏ", class: vowel, height: near_close, backness: front, rounding: rounded, duration_ms: 65,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: "y:", ipa: "yː", class: vowel, height: close, backness: front, rounding: rounded, duration_ms: 110,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: "2:", ipa: "øː", class: vowel, height: close_mid, backness: front, rounding: rounded, duration_ms: 115,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: "9", ipa: "œ", class: vowel, height: open_mid, backness: front, rounding: rounded, duration_ms: 75,
     prior: {LA: mid, PR: high, ST: low, JA: mid}}
  - {symbol: "@", ipa: "ə", class: vowel, height: mid, backness: central, rounding: unrounded, duration_ms: 50,
     prior: {LA: mid, JA: mid}}
  - {symbol: "6", ipa: "ɐ", class: vowel, height: near_open, backness: central, rounding: unrounded, duration_ms: 60,
     prior: {LA: mid, PR: low, JA: mid}}
  - {symbol: aI, ipa: "aɪ", class: vowel, height: open, backness: central, rounding: unrounded, duration_ms: 150,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: aU, ipa: "aʊ", class: vowel, height: open, backness: central, rounding: unrounded, duration_ms: 150,
     prior: {LA: high, PR: mid, JA: high}}
  - {symbol: OY, ipa: "ɔʏ", class: vowel, height: open_mid, backness: back, rounding: rounded, duration_ms: 150,
     prior: {LA: mid, PR: high, JA: mid}}
  # Semivowel
  - {symbol: j, ipa: "j", class: semivowel, place: palatal, manner: approximant, rounding: unrounded, duration_ms: 55,
     prior: {LA: low, ST: high}}
  # Plosives and affricates
  - {symbol: p, ipa: "p", class: consonant, place: bilabial, manner: plosive, voicing: voiceless, duration_ms: 85,
     prior: {LA: closed}}
  - {symbol: b, ipa: "b", class: consonant, place: bilabial, manner: plosive, duration_ms: 65, prior: {LA: closed}}
  - {symbol: t, ipa: "t", class: consonant, place: alveolar, manner: plosive, voicing: voiceless, duration_ms: 75}
  - {symbol: d, ipa: "d", class: consonant, place: alveolar, manner: plosive, duration_ms: 60}
  - {symbol: k, ipa: "k", class: consonant, place: velar, manner: plosive, voicing: voiceless, duration_ms: 80}
  - {symbol: g, ipa: "ɡ", class: consonant, place: velar, manner: plosive, duration_ms: 60}
  - {symbol: "?", ipa: "ʔ", class: consonant, place: glottal, manner: plosive, voicing: voiceless, duration_ms: 40}
  - {symbol: pf, ipa: "pf", class: consonant, place: labiodental, manner: affricate, voicing: voiceless, duration_ms: 110,
     prior: {LA: closed}}
  - {symbol: ts, ipa: "ts", class: consonant, place: alveolar, manner: affricate, voicing: voiceless, duration_ms: 110,
     prior: {JA: low}}
  - {symbol: tS, ipa: "tʃ", class: consonant, place: postalveolar, manner: affricate, voicing: voiceless, rounding: rounded,
     duration_ms: 115, prior: {PR: high, JA: low}}
  - {symbol: dZ, ipa: "dʒ", class: consonant, place: postalveolar, manner: affricate, rounding: rounded, duration_ms: 90,
     prior: {PR: high, JA: low}}
  # Fricatives
  - {symbol: f, ipa: "f", class: consonant, place: labiodental, manner: fricative, voicing: voiceless, duration_ms: 90,
     prior: {LA: low}}
  - {symbol: v, ipa: "v", class: consonant, place: labiodental, manner: fricative, duration_ms: 60, prior: {LA: low}}
  - {symbol: s, ipa: "s", class: consonant, place: alveolar, manner: fricative, voicing: voiceless, duration_ms: 95,
     prior: {JA: low}}
  - {symbol: z, ipa: "z", class: consonant, place: alveolar, manner: fricative, duration_ms: 70, prior: {JA: low}}
  - {symbol: S, ipa: "ʃ", class: consonant, place: postalveolar, manner: fricative, voicing: voiceless, rounding: rounded,
     duration_ms: 100, prior: {PR: high, JA: low}}
  - {symbol: Z, ipa: "ʒ", class: consonant, place: postalveolar, manner: fricative, rounding: rounded, duration_ms: 75,
     prior: {PR: high, JA: low}}
  - {symbol: C, ipa: "ç", class: consonant, place: palatal, manner: fricative, voicing: voiceless, duration_ms: 90}
  - {symbol: x, ipa: "x", class: consonant, place: velar, manner: fricative, voicing: voiceless, duration_ms: 90}
  - {symbol: h, ipa: "h", class: consonant, place: glottal, manner: fricative, voicing: voiceless, duration_ms: 60}
  # Nasals and liquids
  - {symbol: m, ipa: "m", class: consonant, place: bilabial, manner: nasal, nasal: true, duration_ms: 70,
     prior: {LA: closed}}
  - {symbol: n, ipa: "n", class: consonant, place: alveolar, manner: nasal, nasal: true, duration_ms: 60}
  - {symbol: N, ipa: "ŋ", class: consonant, place: velar, manner: nasal, nasal: true, duration_ms: 75}
  - {symbol: l, ipa: "l", class: consonant, place: alveolar, manner: lateral, duration_ms: 60}
  - {symbol: R, ipa: "ʁ", class: consonant, place: uvular, manner: fricative, duration_ms: 55}
  - {symbol: r, ipa: "r", class: consonant, place: alveolar, manner: trill, duration_ms: 55}
