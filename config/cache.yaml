# Compiled NLPs kept on disk (hopper_planner/problem_cache.py), so that a fresh process's first
# plan of a known structure skips the build (CasADi's symbolic derivatives: 1-9 s per structure).
# Entries are keyed by the problem's structure, the CasADi version and a digest of the
# formulation's source; a mismatching (stale) entry is deleted and rebuilt, never used.
directory: ~/.cache/hopper_planner/nlp   # $XDG_CACHE_HOME/hopper_planner/nlp when XDG_CACHE_HOME is
                                         # set; $HOPPER_PLANNER_CACHE_DIR overrides both; "off": none
max_megabytes: 512                       # the directory is trimmed to this, least recently used first
libraries:                               # native libraries of the entries (hopper_planner/native_library.py)
  enabled: true                          # $HOPPER_PLANNER_CACHE_LIBRARIES=off turns them off
  compiler: cc                           # the C compiler, run by a background worker after a plan
  flags: [-O0, -shared, -fPIC]           # -O0: 37 s for the obstacle's 12 MB of C, -O1 143 s
                                         # for 1.2x faster evaluations (measured 2026-12-18)
  timeout_s: 900                         # a compile taking longer is given up (noted .failed)
  nice: 19                               # the worker's niceness: solves keep the CPU first
