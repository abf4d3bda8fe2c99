# core/phonetics: phoneme inventories (data/phonetics/<lang>.yaml), symbol maps
# (data/phonetics/maps/), timed phone sequences, French, English and German text to phonemes
# through libespeak-ng; part of labial_core.
target_sources(labial_core PRIVATE
  inventory.h inventory.cc
  symbol_map.h symbol_map.cc
  phonemize.h phonemize.cc)
target_link_libraries(labial_core PRIVATE yaml-cpp labial::espeak_ng)
# Speech audio: espeak-ng's samples with their phones, WAV through libsndfile.
target_sources(labial_core PRIVATE speech_audio.h speech_audio.cc)
target_link_libraries(labial_core PRIVATE PkgConfig::SNDFILE)

labial_add_test(NAME phonetics_tests
  SRCS
    inventory_test.cc
    symbol_map_test.cc
    phonemize_test.cc
    speech_audio_test.cc
    espeak_check_test.cc
  LINK_LIBS labial_core nlohmann_json::nlohmann_json)
