# Reads a TextGrid with Praat and prints every interval of every interval tier, for
# annotation_tests (TextGridPraat.*): praat --run dump_textgrid.praat FILE
form Dump a TextGrid
  sentence path
endform
grid = Read from file: path$
tiers = Get number of tiers
writeInfoLine: "tiers", tab$, tiers
for tier to tiers
  name$ = Get tier name: tier
  is_interval = Is interval tier: tier
  if is_interval
    count = Get number of intervals: tier
    appendInfoLine: "tier", tab$, name$, tab$, count
    for i to count
      t0 = Get start time of interval: tier, i
      t1 = Get end time of interval: tier, i
      label$ = Get label of interval: tier, i
      appendInfoLine: fixed$(t0, 9), tab$, fixed$(t1, 9), tab$, label$
    endfor
  else
    count = Get number of points: tier
    appendInfoLine: "points", tab$, name$, tab$, count
  endif
endfor
