# Compiled NLPs kept on disk (hopper_planner/problem_cache.py), so that a fresh process's first
# plan of a known structure skips the build (CasADi's symbolic derivatives: 1-9 s per structure).
# Entries are keyed by the problem's structure, the CasADi version and a digest of the
# formulation's source; a mismatching (stale) entry is deleted and rebuilt, never used.
directory: ~/.cache/hopper_planner/nlp   # $XDG_CACHE_HOME/hopper_planner/nlp when XDG_CACHE_HOME is
                                         # set; $HOPPER_PLANNER_CACHE_DIR overrides both; "off": none
max_megabytes: 512                       # the directory is trimmed to this, least recently used first
