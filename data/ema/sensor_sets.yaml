# EMA sensor sets: how the four labial parameters are computed from the sensors of an EMA
# recording (params/ema_sensor_sets.h). Data, not code: a lab with other sensors or axes adds a set.
#
# A set applies to a recording of one of its `formats` whose sensors include every name in
# `require`; the first matching set wins (or the one named with --sensor-set). Each parameter is
#   {distance: [A, B]}                     Euclidean distance A-B (closure gives the sensors' gap)
#   {distance: [A, B], axis: z}            signed component of B - A along the axis
#   {mean_of: [A, ...], axis: -z}          coordinate of the sensors' mean along the axis
# with optional `deviation: true|false` (default false for distance, true for mean_of: deviation
# from the value at the recording's mean sensor positions) and `scale` (default 1).
# A parameter left out is unavailable for that set (NaN, available = false), never zeros.
labial_ema_sensor_sets: 1
sets:
  - name: haskins_ieee
    description: >-
      Haskins IEEE rate corpus (NDI Wave, head-corrected, mm): x anterior, y lateral (towards the
      ML side), z up. ML is one mouth corner: on a symmetric face the corner distance changes by
      twice its lateral shift.
    formats: [mat]
    require: [UL, LL, JAW]
    params:
      LA: {distance: [UL, LL]}
      PR: {mean_of: [UL, LL], axis: x}
      ST: {mean_of: [ML], axis: y, scale: 2}
      JA: {mean_of: [JAW], axis: -z}
  - name: emu_ema
    description: >-
      EMU-webApp EMA bundles (IPS Munich, AG500-style, mm): y runs back to front with anterior
      towards -y (the lips lie in front of the jaw sensor), z up, x lateral. No mouth-corner
      sensor: ST is unavailable.
    formats: [json]
    require: [upper_lip, lower_lip, jaw]
    params:
      LA: {distance: [upper_lip, lower_lip]}
      PR: {mean_of: [upper_lip, lower_lip], axis: -y}
      JA: {mean_of: [jaw], axis: -z}
