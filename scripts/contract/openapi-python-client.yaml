# openapi-python-client settings for scripts/contract-check: no formatter run
# on the generated code (the check reads which modules exist, not their style).
post_hooks: []
