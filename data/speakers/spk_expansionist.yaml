# A synthetic French speaker with an expansionist anticipation strategy (Abry & Lallouache's MEM):
# a gesture starts at least lead_ms before its segment, earlier in proportion to the neutral
# interval before it (lengthened, never shortened). Every key is optional (simulator/speaker.h).
speaker: {id: spk_expansionist, language: fr}
strategy: expansionist
anticipation:
  lead_ms: 80
  expansion: 0.7
  reach_fraction: 0.5
closure_mm: 4.0
dynamics:
  vowel_stiffness_per_s: {LA: 34, PR: 26, ST: 26, JA: 28}
