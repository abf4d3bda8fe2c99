# French phoneme inventory (standard French, SAMPA symbols are canonical).
#
# Each phoneme: symbol (canonical, SAMPA), ipa, class (vowel | semivowel | consonant), and its
# articulatory features: place, manner, voicing (voiced | voiceless), height, backness, rounding
# (rounded | unrounded | none), nasal (true | false); duration_ms, a typical duration in connected
# speech (a hint for simulators); prior: the labial parameters the phoneme CONSTRAINS, each with a
# target hint (closed | low | mid | high | any). Parameters not listed are neutral for the phoneme.
# The prior follows Robert et al. (AVSP 2005; Interspeech 2007): vowels constrain lip opening,
# stretching and protrusion (and the jaw); bilabials need closure (LA closed) and constrain neither
# stretching nor protrusion; labiodentals constrain LA; /S Z w H/ are protruded; sibilants need a
# raised jaw. Training re-learns the prior from the speaker's data.
language: fr
name: French
phonemes:
  # Oral vowels
  - {symbol: i, ipa: "i", class: vowel, height: close, backness: front, rounding: unrounded, duration_ms: 80,
     prior: {LA: low, PR: low, ST: high, JA: low}}
  - {symbol: e, ipa: "e", class: vowel, height: close_mid, backness: front, rounding: unrounded, duration_ms: 85,
     prior: {LA: mid, PR: low, ST: high, JA: low}}
  - {symbol: E, ipa: "ɛ", class: vowel, height: open_mid, backness: front, rounding: unrounded, duration_ms: 90,
     prior: {LA: mid, PR: low, ST: high, JA: mid}}
  - {symbol: a, ipa: "a", class: vowel, height: open, backness: front, rounding: unrounded, duration_ms: 95,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: A, ipa: "ɑ", class: vowel, height: open, backness: back, rounding: unrounded, duration_ms: 100,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: O, ipa: "ɔ", class: vowel, height: open_mid, backness: back, rounding: rounded, duration_ms: 90,
     prior: {LA: mid, PR: high, ST: low, JA: mid}}
  - {symbol: o, ipa: "o", class: vowel, height: close_mid, backness: back, rounding: rounded, duration_ms: 90,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: u, ipa: "u", class: vowel, height: close, backness: back, rounding: rounded, duration_ms: 85,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: y, ipa: "y", class: vowel, height: close, backness: front, rounding: rounded, duration_ms: 85,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: "2", ipa: "ø", class: vowel, height: close_mid, backness: front, rounding: rounded, duration_ms: 90,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: "9", ipa: "œ", class: vowel, height: open_mid, backness: front, rounding: rounded, duration_ms: 90,
     prior: {LA: mid, PR: high, ST: low, JA: mid}}
  - {symbol: "@", ipa: "ə", class: vowel, height: mid, backness: central, rounding: rounded, duration_ms: 60,
     prior: {LA: mid, PR: mid, ST: low, JA: mid}}
  # Nasal vowels
  - {symbol: e~, ipa: "ɛ̃", class: vowel, height: open_mid, backness: front, rounding: unrounded, nasal: true, duration_ms: 110,
     prior: {LA: mid, PR: low, ST: high, JA: mid}}
  - {symbol: a~, ipa: "ɑ̃", class: vowel, height: open, backness: back, rounding: unrounded, nasal: true, duration_ms: 115,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: o~, ipa: "ɔ̃", class: vowel, height: open_mid, backness: back, rounding: rounded, nasal: true, duration_ms: 115,
     prior: {LA: low, PR: high, ST: low, JA: mid}}
  - {symbol: 9~, ipa: "œ̃", class: vowel, height: open_mid, backness: front, rounding: rounded, nasal: true, duration_ms: 110,
     prior: {LA: mid, PR: high, ST: low, JA: mid}}
  # Semivowels
  - {symbol: j, ipa: "j", class: semivowel, place: palatal, manner: approximant, rounding: unrounded, duration_ms: 50,
     prior: {LA: low, ST: high}}
  - {symbol: w, ipa: "w", class: semivowel, place: labiovelar, manner: approximant, rounding: rounded, duration_ms: 50,
     prior: {LA: low, PR: high, ST: low}}
  - {symbol: H, ipa: "ɥ", class: semivowel, place: labiopalatal, manner: approximant, rounding: rounded, duration_ms: 50,
     prior: {LA: low, PR: high, ST: low}}
  # Plosives
  - {symbol: p, ipa: "p", class: consonant, place: bilabial, manner: plosive, voicing: voiceless, duration_ms: 85,
     prior: {LA: closed}}
  - {symbol: b, ipa: "b", class: consonant, place: bilabial, manner: plosive, duration_ms: 70,
     prior: {LA: closed}}
  - {symbol: t, ipa: "t", class: consonant, place: alveolar, manner: plosive, voicing: voiceless, duration_ms: 75}
  - {symbol: d, ipa: "d", class: consonant, place: alveolar, manner: plosive, duration_ms: 65}
  - {symbol: k, ipa: "k", class: consonant, place: velar, manner: plosive, voicing: voiceless, duration_ms: 80}
  - {symbol: g, ipa: "ɡ", class: consonant, place: velar, manner: plosive, duration_ms: 65}
  # Fricatives
  - {symbol: f, ipa: "f", class: consonant, place: labiodental, manner: fricative, voicing: voiceless, duration_ms: 90,
     prior: {LA: low}}
  - {symbol: v, ipa: "v", class: consonant, place: labiodental, manner: fricative, duration_ms: 65,
     prior: {LA: low}}
  - {symbol: s, ipa: "s", class: consonant, place: alveolar, manner: fricative, voicing: voiceless, duration_ms: 95,
     prior: {JA: low}}
  - {symbol: z, ipa: "z", class: consonant, place: alveolar, manner: fricative, duration_ms: 75,
     prior: {JA: low}}
  - {symbol: S, ipa: "ʃ", class: consonant, place: postalveolar, manner: fricative, voicing: voiceless, rounding: rounded, duration_ms: 95,
     prior: {PR: high, JA: low}}
  - {symbol: Z, ipa: "ʒ", class: consonant, place: postalveolar, manner: fricative, rounding: rounded, duration_ms: 75,
     prior: {PR: high, JA: low}}
  - {symbol: R, ipa: "ʁ", class: consonant, place: uvular, manner: fricative, duration_ms: 55}
  # Nasals
  - {symbol: m, ipa: "m", class: consonant, place: bilabial, manner: nasal, nasal: true, duration_ms: 70,
     prior: {LA: closed}}
  - {symbol: n, ipa: "n", class: consonant, place: alveolar, manner: nasal, nasal: true, duration_ms: 65}
  - {symbol: J, ipa: "ɲ", class: consonant, place: palatal, manner: nasal, nasal: true, duration_ms: 75}
  - {symbol: N, ipa: "ŋ", class: consonant, place: velar, manner: nasal, nasal: true, duration_ms: 75}
  # Liquids
  - {symbol: l, ipa: "l", class: consonant, place: alveolar, manner: lateral, duration_ms: 55}
