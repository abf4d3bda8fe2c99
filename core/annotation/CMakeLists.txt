# core/annotation: time-aligned annotations (Praat TextGrid, HTK .lab, MBROLA .pho, JSON), part of
# labial_core.
target_sources(labial_core PRIVATE
  annotation.h annotation.cc
  internal.h
  text_encoding.cc
  textgrid.cc
  lab_pho.cc
  json_format.cc)
target_link_libraries(labial_core PRIVATE nlohmann_json::nlohmann_json)
