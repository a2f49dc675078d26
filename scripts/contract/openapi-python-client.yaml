# openapi-python-client settings for scripts/contract-check: no formatter run
# on the generated code (the check reads which modules exist, not their style).
post_hooks: []
# A line's span table is sent as text/csv: the generator has no CSV body, so
# it is generated as a raw-bytes body (as application/octet-stream would be);
# the generated client still sends it with Content-Type: text/csv.
content_type_overrides:
  text/csv: application/octet-stream
