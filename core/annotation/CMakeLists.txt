# core/annotation: adds its sources to labial_core with target_sources(labial_core PRIVATE ...) and its own tests.
