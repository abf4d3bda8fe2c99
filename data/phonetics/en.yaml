# American English phoneme inventory, ARPAbet symbols (CMUdict, without stress digits) are canonical.
# Fields as in fr.yaml. Diphthongs (AW AY EY OW OY) carry the features of their onset; their prior
# follows the lip gesture that dominates them. English /r/ and the postalveolars are lip-rounded.
language: en
name: English (American, ARPAbet)
phonemes:
  # Vowels
  - {symbol: IY, ipa: "i", class: vowel, height: close, backness: front, rounding: unrounded, duration_ms: 95,
     prior: {LA: low, PR: low, ST: high, JA: low}}
  - {symbol: IH, ipa: "ɪ", class: vowel, height: near_close, backness: front, rounding: unrounded, duration_ms: 70,
     prior: {LA: low, PR: low, ST: high, JA: low}}
  - {symbol: EY, ipa: "eɪ", class: vowel, height: close_mid, backness: front, rounding: unrounded, duration_ms: 120,
     prior: {LA: mid, PR: low, ST: high, JA: mid}}
  - {symbol: EH, ipa: "ɛ", class: vowel, height: open_mid, backness: front, rounding: unrounded, duration_ms: 85,
     prior: {LA: mid, PR: low, ST: high, JA: mid}}
  - {symbol: AE, ipa: "æ", class: vowel, height: near_open, backness: front, rounding: unrounded, duration_ms: 120,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: AA, ipa: "ɑ", class: vowel, height: open, backness: back, rounding: unrounded, duration_ms: 115,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: AO, ipa: "ɔ", class: vowel, height: open_mid, backness: back, rounding: rounded, duration_ms: 115,
     prior: {LA: mid, PR: high, ST: low, JA: high}}
  - {symbol: AH, ipa: "ʌ", class: vowel, height: open_mid, backness: central, rounding: unrounded, duration_ms: 65,
     prior: {LA: mid, PR: low, ST: mid, JA: mid}}
  - {symbol: UH, ipa: "ʊ", class: vowel, height: near_close, backness: back, rounding: rounded, duration_ms: 75,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: UW, ipa: "u", class: vowel, height: close, backness: back, rounding: rounded, duration_ms: 100,
     prior: {LA: low, PR: high, ST: low, JA: low}}
  - {symbol: OW, ipa: "oʊ", class: vowel, height: close_mid, backness: back, rounding: rounded, duration_ms: 120,
     prior: {LA: low, PR: high, ST: low, JA: mid}}
  - {symbol: ER, ipa: "ɝ", class: vowel, height: mid, backness: central, rounding: rounded, duration_ms: 110,
     prior: {LA: low, PR: mid, ST: low, JA: mid}}
  - {symbol: AW, ipa: "aʊ", class: vowel, height: open, backness: front, rounding: unrounded, duration_ms: 150,
     prior: {LA: high, PR: mid, JA: high}}
  - {symbol: AY, ipa: "aɪ", class: vowel, height: open, backness: front, rounding: unrounded, duration_ms: 150,
     prior: {LA: high, PR: low, ST: mid, JA: high}}
  - {symbol: OY, ipa: "ɔɪ", class: vowel, height: open_mid, backness: back, rounding: rounded, duration_ms: 160,
     prior: {LA: mid, PR: high, JA: mid}}
  # Semivowels
  - {symbol: Y, ipa: "j", class: semivowel, place: palatal, manner: approximant, rounding: unrounded, duration_ms: 55,
     prior: {LA: low, ST: high}}
  - {symbol: W, ipa: "w", class: semivowel, place: labiovelar, manner: approximant, rounding: rounded, duration_ms: 55,
     prior: {LA: low, PR: high, ST: low}}
  # Consonants
  - {symbol: P, ipa: "p", class: consonant, place: bilabial, manner: plosive, voicing: voiceless, duration_ms: 85,
     prior: {LA: closed}}
  - {symbol: B, ipa: "b", class: consonant, place: bilabial, manner: plosive, duration_ms: 65, prior: {LA: closed}}
  - {symbol: M, ipa: "m", class: consonant, place: bilabial, manner: nasal, nasal: true, duration_ms: 70,
     prior: {LA: closed}}
  - {symbol: F, ipa: "f", class: consonant, place: labiodental, manner: fricative, voicing: voiceless, duration_ms: 95,
     prior: {LA: low}}
  - {symbol: V, ipa: "v", class: consonant, place: labiodental, manner: fricative, duration_ms: 60, prior: {LA: low}}
  - {symbol: TH, ipa: "θ", class: consonant, place: dental, manner: fricative, voicing: voiceless, duration_ms: 90}
  - {symbol: DH, ipa: "ð", class: consonant, place: dental, manner: fricative, duration_ms: 45}
  - {symbol: T, ipa: "t", class: consonant, place: alveolar, manner: plosive, voicing: voiceless, duration_ms: 70}
  - {symbol: D, ipa: "d", class: consonant, place: alveolar, manner: plosive, duration_ms: 55}
  - {symbol: S, ipa: "s", class: consonant, place: alveolar, manner: fricative, voicing: voiceless, duration_ms: 100,
     prior: {JA: low}}
  - {symbol: Z, ipa: "z", class: consonant, place: alveolar, manner: fricative, duration_ms: 75, prior: {JA: low}}
  - {symbol: SH, ipa: "ʃ", class: consonant, place: postalveolar, manner: fricative, voicing: voiceless, rounding: rounded,
     duration_ms: 105, prior: {PR: high, JA: low}}
  - {symbol: ZH, ipa: "ʒ", class: consonant, place: postalveolar, manner: fricative, rounding: rounded, duration_ms: 80,
     prior: {PR: high, JA: low}}
  - {symbol: CH, ipa: "tʃ", class: consonant, place: postalveolar, manner: affricate, voicing: voiceless, rounding: rounded,
     duration_ms: 110, prior: {PR: high, JA: low}}
  - {symbol: JH, ipa: "dʒ", class: consonant, place: postalveolar, manner: affricate, rounding: rounded, duration_ms: 85,
     prior: {PR: high, JA: low}}
  - {symbol: N, ipa: "n", class: consonant, place: alveolar, manner: nasal, nasal: true, duration_ms: 60}
  - {symbol: NG, ipa: "ŋ", class: consonant, place: velar, manner: nasal, nasal: true, duration_ms: 75}
  - {symbol: K, ipa: "k", class: consonant, place: velar, manner: plosive, voicing: voiceless, duration_ms: 80}
  - {symbol: G, ipa: "ɡ", class: consonant, place: velar, manner: plosive, duration_ms: 60}
  - {symbol: HH, ipa: "h", class: consonant, place: glottal, manner: fricative, voicing: voiceless, duration_ms: 60}
  - {symbol: L, ipa: "l", class: consonant, place: alveolar, manner: lateral, duration_ms: 60}
  - {symbol: R, ipa: "ɹ", class: consonant, place: alveolar, manner: approximant, rounding: rounded, duration_ms: 60,
     prior: {PR: mid}}
