# Lint rules for the HTTP contract, api/openapi.yaml; scripts/contract-check
# runs `redocly lint` with this file (pinned in scripts/contract/package.json).
# The bar is zero errors and zero warnings: every rule below is an error.

# No usage data leaves the machine.
telemetry: off

extends:
  # Every recommended rule (the OpenAPI structure, refs, operationIds, security,
  # parameters, servers, ...), with its warnings raised to errors.
  - recommended-strict

rules:
  # /healthz and /readyz take no input and are open without a token: no 4xx
  # answer is theirs to document. Every other operation lists its 4xx answers,
  # and tests/service/service_contract.rs checks them against real answers.
  operation-4xx-response: off

  # Beyond the recommended set, the rules this contract promises:
  # every error is RFC 9457 problem+json (api/README.md "Errors")...
  operation-4xx-problem-details-rfc7807: error
  # ...JSON in (and a line's span table as CSV), and out only JSON,
  # problem+json, the SVG plots, text and a line's CSV table.
  request-mime-type:
    severity: error
    allowedValues: [application/json, text/csv]
  response-mime-type:
    severity: error
    allowedValues: [application/json, application/problem+json, image/svg+xml, text/plain, text/csv]
  # The headers a client acts on are declared where they are sent.
  response-contains-header:
    severity: error
    names:
      '202': [Location]
      '401': [WWW-Authenticate]
      '429': [Retry-After]
      '503': [Retry-After]
  # Named schemas only once, every declared component used, every required
  # property defined, enums and types consistent.
  component-name-unique: error
  no-unused-components: error
  no-required-schema-properties-undefined: error
  no-schema-type-mismatch: error
  no-enum-type-mismatch: error
  # One tag per operation (the generated clients group by it), every tag described.
  operation-singular-tag: error
  tag-description: error
  no-ambiguous-paths: error
