# corpus_manifest: see MANIFEST.md. Targets are added here as the stage lands.
# The manifest schema (MANIFEST.md), the example (example.yaml + example/), and a test that the
# example loads with every check and that `labial manifest check` accepts it and rejects a broken copy.
labial_add_test(NAME corpus_manifest_tests
  SRCS example_test.cc
  LINK_LIBS labial_core)
