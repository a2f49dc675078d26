# The stockbridge HTTP API. Written by hand; the server serves this very
# document as /openapi.json and the tests keep every route of the router
# documented here. Field names and units follow docs/interfaces.md "Key output fields".
openapi: 3.1.0
info:
  title: stockbridge
  version: 0.1.0
  summary: How many Stockbridge dampers to put on a conductor span, and where.
  description: |
    Short queries (modes, response, impedance, identify, catalogue) answer at once; an
    optimisation is an asynchronous job: `POST /v1/optimisations` answers 202
    with `Location`, then poll `GET /v1/optimisations/{id}` for status,
    progress and result, and `DELETE` it to cancel. A whole line of spans is
    a job too (`POST /v1/lines`, JSON or a CSV span table; its answer as JSON
    or CSV). Jobs are stored before the 202 is sent and survive a restart of
    the server; with a PostgreSQL store, any number of servers share them
    and every route answers the same on every server.

    Every error is `application/problem+json` (RFC 9457); a 422 lists every
    bad field as `errors: [{path, reason}]`.

    When the server runs with `STOCKBRIDGE_TOKEN` set, every route except
    `/healthz` and `/readyz` requires `Authorization: Bearer <token>`.
  license:
    name: MIT OR Apache-2.0
    identifier: MIT OR Apache-2.0
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
tags:
  - name: analysis
    description: Synchronous computations on one span.
  - name: optimisation
    description: Damper placement as asynchronous, persistent jobs.
  - name: line
    description: A whole line of spans as one asynchronous, persistent job.
  - name: catalogue
    description: Built-in conductors and dampers.
  - name: operations
    description: Health, readiness, metrics and this document.

paths:
  /v1/modes:
    post:
      tags: [analysis]
      operationId: modes
      summary: Natural frequencies of the coupled conductor–damper span.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Case'}
            examples:
              span:
                externalValue: examples/modes.json
      responses:
        '200':
          description: The modes found, the model size and the assumptions made.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ModesAnswer'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '408': {$ref: '#/components/responses/BodyTimeout'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/response:
    post:
      tags: [analysis]
      operationId: response
      summary: Aeolian response over the wind band, with the strain ratio at every clamp.
      description: |
        JSON by default, headed by `summary` (verdict, worst clamp, governing
        frequencies) and listing the resonances `response.detail` asks for
        (`worst`, the default: those at the governing frequencies; `all`:
        every frequency); the summary as one screen of text with
        `?format=text` or `Accept: text/plain`; an SVG plot with
        `?format=svg` or `Accept: image/svg+xml`: the worst strain ratio
        against wind speed (bare span and with the dampers), or with
        `?plot=envelope` the amplitude envelope along the span at the worst
        frequency with a panel for each end zone (|w| from the clamp past the
        dampers, the clamp and every damper marked). Every plot carries a
        caption naming the case (conductor, span, tension, dampers, limit).
      parameters:
        - $ref: '#/components/parameters/ResponseFormat'
        - name: plot
          in: query
          description: |
            Which plot an SVG answer draws: `strain` (the default) or
            `envelope`. Checked on every request, JSON or SVG; any other
            value is a 400 naming `plot`. A JSON answer is the same whatever
            it says.
          schema: {type: string, enum: [strain, envelope], default: strain}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/Case'}
            examples:
              span:
                externalValue: examples/response.json
      responses:
        '200':
          description: The summary, the resonances over the band and the worst clamp.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ResponseAnswer'}
            image/svg+xml:
              schema:
                type: string
                description: An SVG document.
            text/plain:
              schema:
                type: string
                description: 'The summary as at most about 30 lines of at most 100 characters (UTF-8): the case, the model, the band, the verdict, the worst clamp, the governing frequencies and how many assumptions the JSON holds.'
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '408': {$ref: '#/components/responses/BodyTimeout'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/dampers/impedance:
    post:
      tags: [analysis]
      operationId: impedance
      summary: Laboratory impedance curve of one damper (clamp driven, clamp fixed to a shaker).
      description: |
        JSON by default; an SVG plot of magnitude, phase and power with
        `?format=svg` or `Accept: image/svg+xml`.
      parameters:
        - $ref: '#/components/parameters/Format'
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/ImpedanceRequest'}
            examples:
              catalogue:
                externalValue: examples/impedance.json
      responses:
        '200':
          description: Impedance magnitude, phase and dissipated power at each frequency.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ImpedanceAnswer'}
            image/svg+xml:
              schema:
                type: string
                description: An SVG document.
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '408': {$ref: '#/components/responses/BodyTimeout'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/dampers/identify:
    post:
      tags: [analysis]
      operationId: identify
      summary: A damper record fitted to a measured IEC 61897 curve (docs/physics.md §3c).
      description: |
        Bounded least squares on log|Z| and phase (log|Z| and Re Z where a
        point gives only its power), from several seeded starts: per arm EI,
        counterweight mass, rotary inertia, CG offset and loss factor; the
        clamp mass is what the stated mass leaves. Arm lengths, messenger
        mass per metre and the clamp's height and inertia are given or
        defaulted (the lab curve cannot tell them; see `assumptions`). The
        answer's `damper` is a damper record, usable as it is wherever a
        damper object is. JSON by default; the measured and identified curves
        as an SVG plot with `?format=svg` or `Accept: image/svg+xml`.
      parameters:
        - $ref: '#/components/parameters/Format'
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/IdentifyRequest'}
            examples:
              rte-z5:
                externalValue: examples/identify.json
      responses:
        '200':
          description: The identified damper, the fitted curve beside the measured one and the fit's quality.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/IdentifyAnswer'}
            image/svg+xml:
              schema:
                type: string
                description: An SVG document.
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '408': {$ref: '#/components/responses/BodyTimeout'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/optimisations:
    post:
      tags: [optimisation]
      operationId: submitOptimisation
      summary: Submit a damper placement optimisation as a job.
      description: |
        The case is checked first (422 now rather than a failed job later),
        then the job takes a place in the bounded queue (429 with
        `Retry-After` when it is full), then its row is committed, then the
        answer is sent. With `Idempotency-Key`, a retry with the same key and
        the same body (equal as JSON) answers with the job already made
        (header `Idempotent-Replayed: true`); the same key with a different
        body is a 422.
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/OptimisationRequest'}
            examples:
              one-per-end:
                externalValue: examples/optimisation.json
      responses:
        '202':
          description: The job is stored and queued; poll the `Location`.
          headers:
            Location:
              description: Path of the job, `/v1/optimisations/{id}`.
              required: true
              schema: {type: string}
            Idempotent-Replayed:
              description: '`true` when an earlier job with the same Idempotency-Key is returned.'
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Job'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '408': {$ref: '#/components/responses/BodyTimeout'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '429': {$ref: '#/components/responses/QueueFull'}
        '503': {$ref: '#/components/responses/Unavailable'}
    get:
      tags: [optimisation]
      operationId: listOptimisations
      summary: List jobs, newest first, by pages.
      parameters:
        - name: status
          in: query
          description: Only jobs in this status.
          schema: {$ref: '#/components/schemas/JobStatus'}
        - name: limit
          in: query
          description: Jobs per page (default 20).
          schema: {type: integer, minimum: 1, maximum: 100, default: 20}
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema: {type: string}
      responses:
        '200':
          description: One page of jobs (without their results).
          content:
            application/json:
              schema: {$ref: '#/components/schemas/JobList'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/optimisations/{id}:
    parameters:
      - name: id
        in: path
        required: true
        description: The job id from the `Location` of the 202.
        schema: {type: string}
    get:
      tags: [optimisation]
      operationId: getOptimisation
      summary: Status, progress and (once succeeded) result of a job.
      description: |
        JSON by default. With `?format=svg` or `Accept: image/svg+xml`, a
        succeeded job answers the bar chart of its result instead: the
        judged worst ratio of each count's best design and of each rule of
        thumb, coloured against the margin and the limit, with a legend and
        the case's caption. Any other job has no result to draw: 409.
      parameters:
        - $ref: '#/components/parameters/Format'
      responses:
        '200':
          description: The job, or the bar chart of its result.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Job'}
            image/svg+xml:
              schema:
                type: string
                description: An SVG document.
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409':
          description: An SVG was asked for and the job has not succeeded (queued, running, failed or cancelled).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
    delete:
      tags: [optimisation]
      operationId: cancelOptimisation
      summary: Cancel a queued or running job.
      description: |
        A queued job never starts; a running one is asked to stop at its next
        check and its outcome is discarded. The job is `cancelled` at once.
      responses:
        '200':
          description: The job, now cancelled.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Job'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409':
          description: The job has already finished (succeeded, failed or cancelled).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/lines:
    post:
      tags: [line]
      operationId: submitLine
      summary: Submit a whole line of spans as one job.
      description: |
        A line is the shared settings of an optimisation (conductor, candidate
        dampers, wind, self-damping, limit, search) and its spans, as JSON;
        or only its span table as CSV (`Content-Type: text/csv`, units in the
        column headers, docs/interfaces.md "Line request"), the shared settings
        then taking their defaults. Every span is checked before the job
        exists: all bad spans or rows are listed at once in one 422 (paths
        `spans[i].field`, or the CSV row and column). Spans whose
        single-span requests are equal (after unit conversion) are computed
        once. Queue, idempotency and
        persistence are those of `POST /v1/optimisations`; the stored
        request is the line as JSON either way.
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/LineRequest'}
            examples:
              short-line:
                externalValue: examples/line.json
          text/csv:
            schema:
              type: string
              description: 'The span table: a header row (`id`, a length column, one tension column, optional `terrain`, `supports`, `conductor`), one row per span.'
      responses:
        '202':
          description: The line is stored and queued; poll the `Location`.
          headers:
            Location:
              description: Path of the job, `/v1/lines/{id}`.
              required: true
              schema: {type: string}
            Idempotent-Replayed:
              description: '`true` when an earlier job with the same Idempotency-Key is returned.'
              schema: {type: string}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/LineJob'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '408': {$ref: '#/components/responses/BodyTimeout'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/UnsupportedMediaType'}
        '422': {$ref: '#/components/responses/Invalid'}
        '429': {$ref: '#/components/responses/QueueFull'}
        '503': {$ref: '#/components/responses/Unavailable'}
    get:
      tags: [line]
      operationId: listLines
      summary: List line jobs, newest first, by pages.
      parameters:
        - name: status
          in: query
          description: Only jobs in this status.
          schema: {$ref: '#/components/schemas/JobStatus'}
        - name: limit
          in: query
          description: Jobs per page (default 20).
          schema: {type: integer, minimum: 1, maximum: 100, default: 20}
        - name: cursor
          in: query
          description: The `next_cursor` of the previous page.
          schema: {type: string}
      responses:
        '200':
          description: One page of line jobs (without their results).
          content:
            application/json:
              schema: {$ref: '#/components/schemas/LineJobList'}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/lines/{id}:
    parameters:
      - name: id
        in: path
        required: true
        description: The job id from the `Location` of the 202.
        schema: {type: string}
    get:
      tags: [line]
      operationId: getLine
      summary: Status, per-span progress and (once succeeded) the line's answer.
      description: |
        JSON by default. With `Accept: text/csv` or `?format=csv`, a succeeded
        line answers its table: one row per span (id, verdict, dampers per
        end, distances, damper or mass split, worst ratio, governing
        scenario); with `Accept: text/plain` or `?format=text`, a text
        summary. Any other job has no answer to tabulate: 409.
      parameters:
        - name: format
          in: query
          description: '`csv` for the span table (as `Accept: text/csv`), `text` for the summary (as `Accept: text/plain`); `json` forces JSON.'
          schema: {type: string, enum: [json, csv, text]}
      responses:
        '200':
          description: The job, or its answer as a table or text.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/LineJob'}
            text/csv:
              schema: {type: string, description: 'RFC 4180, header row first.'}
            text/plain:
              schema: {type: string}
        '400': {$ref: '#/components/responses/Malformed'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409':
          description: A table or summary was asked for and the job has not succeeded.
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '500': {$ref: '#/components/responses/Internal'}
        '503': {$ref: '#/components/responses/Unavailable'}
    delete:
      tags: [line]
      operationId: cancelLine
      summary: Cancel a queued or running line.
      description: |
        Spans not started never start; a running span is asked to stop. The
        job is `cancelled` at once.
      responses:
        '200':
          description: The job, now cancelled.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/LineJob'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '409':
          description: The job has already finished (succeeded, failed or cancelled).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /v1/catalog/conductors:
    get:
      tags: [catalogue]
      operationId: conductors
      summary: The catalogue's conductors, built-in and from user catalogues (use their `id` in a case).
      responses:
        '200':
          description: Every conductor record, each with its `origin`.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ConductorList'}
        '401': {$ref: '#/components/responses/Unauthorized'}

  /v1/catalog/dampers:
    get:
      tags: [catalogue]
      operationId: dampers
      summary: The catalogue's Stockbridge dampers, built-in and from user catalogues (use their `id` in a case).
      responses:
        '200':
          description: Every damper record, each with its `origin`.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/DamperList'}
        '401': {$ref: '#/components/responses/Unauthorized'}

  /healthz:
    get:
      tags: [operations]
      operationId: health
      summary: Liveness; never needs a token.
      security: [{}]
      responses:
        '200':
          description: The process answers.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Status'}

  /readyz:
    get:
      tags: [operations]
      operationId: ready
      summary: Readiness (the job store answers, not shutting down); never needs a token.
      security: [{}]
      responses:
        '200':
          description: Ready to take requests.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Status'}
        '503': {$ref: '#/components/responses/Unavailable'}

  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      summary: Prometheus metrics (requests by route and status, latency, jobs by status, queue depth).
      responses:
        '200':
          description: Prometheus text exposition format 0.0.4.
          content:
            text/plain:
              schema: {type: string}
        '401': {$ref: '#/components/responses/Unauthorized'}

  /openapi.json:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document, as JSON.
      responses:
        '200':
          description: The OpenAPI 3.1 document.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/OpenApiDocument'}
        '401': {$ref: '#/components/responses/Unauthorized'}

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: Required on every route but /healthz and /readyz when the server has STOCKBRIDGE_TOKEN set.

  parameters:
    Format:
      name: format
      in: query
      description: '`svg` for a plot instead of JSON (as `Accept: image/svg+xml`).'
      schema: {type: string, enum: [json, svg]}
    ResponseFormat:
      name: format
      in: query
      description: '`svg` for the strain plot (as `Accept: image/svg+xml`), `text` for the text summary (as `Accept: text/plain`); `json` forces JSON.'
      schema: {type: string, enum: [json, svg, text]}
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      description: Any string of 1 to 255 visible characters chosen by the client; a retry with the same key and body returns the same job.
      schema: {type: string, minLength: 1, maxLength: 255}

  responses:
    Malformed:
      description: The body is not JSON (or repeats a key), or a query parameter is malformed.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Unauthorized:
      description: A bearer token is required and was missing or wrong.
      headers:
        WWW-Authenticate:
          description: '`Bearer`.'
          required: true
          schema: {type: string}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    NotFound:
      description: No such job.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    BodyTimeout:
      description: "The body did not arrive within the server's body-read timeout (30 s unless configured); the connection is closed."
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    TooLarge:
      description: The body is larger than the server's limit (1 MiB unless configured).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    UnsupportedMediaType:
      description: The request's `Content-Type` names a media type other than JSON.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Invalid:
      description: JSON that cannot describe a real span (or exceeds a service limit); every bad field is listed with its path.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    QueueFull:
      description: The job queue is full; retry after the given seconds. Nothing was stored.
      headers:
        Retry-After:
          description: Seconds to wait before retrying.
          required: true
          schema: {type: integer}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Internal:
      description: The computation failed (a defect or a numerical breakdown).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Unavailable:
      description: Overloaded, past the request time limit, shutting down, or the job store is unavailable; retry later.
      headers:
        Retry-After:
          description: Seconds to wait before retrying.
          required: true
          schema: {type: integer}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}

  schemas:
    # Errors and small answers.
    Problem:
      type: object
      description: RFC 9457 problem details.
      required: [type, title, status, detail]
      properties:
        type: {type: string, description: 'A URI naming the kind of problem, e.g. `urn:stockbridge:problem:invalid-request`.'}
        title: {type: string, description: The HTTP status's reason phrase.}
        status: {type: integer, description: The HTTP status code.}
        detail: {type: string, description: 'What was wrong, in words naming the field or the limit.'}
        errors:
          type: array
          description: 'Present on 422: every bad field (at most 100; see `errors_omitted`).'
          items: {$ref: '#/components/schemas/FieldError'}
        errors_omitted:
          type: integer
          minimum: 1
          description: 'Present on a 422 with more than 100 bad fields: how many are left out of `errors`.'
        request_id:
          type: string
          description: The id of the request, as the server logged it; quote it when reporting a problem.

    FieldError:
      type: object
      description: One bad field of a request.
      required: [path, reason]
      properties:
        path: {type: string, description: 'Path from the document root, e.g. `dampers[1].distance_m`; `$` for the whole document.'}
        reason: {type: string, description: What is wrong with it.}

    Status:
      type: object
      description: The answer of a probe.
      required: [status]
      properties:
        status: {type: string, description: '`ok` (liveness) or `ready` (readiness).'}

    OpenApiDocument:
      type: object
      description: An OpenAPI 3.1 document (this one).

    ConductorList:
      type: object
      description: The catalogue's conductors; every record has its `origin`.
      required: [conductors]
      properties:
        conductors:
          type: array
          items: {$ref: '#/components/schemas/ConductorData'}

    DamperList:
      type: object
      description: The catalogue's dampers; every record has its `origin`.
      required: [dampers]
      properties:
        dampers:
          type: array
          items: {$ref: '#/components/schemas/DamperData'}

    # Requests.
    Case:
      type: object
      description: One span; every operation takes it. Defaults are written back in `assumptions`.
      required: [conductor, span]
      additionalProperties: false
      properties:
        units: {type: string, enum: [si, us], description: 'The unit system of the fields that have a US twin (default si); `us` takes the `_ft`, `_in`, `lbf` and `_lb_ft` fields instead of their SI twins (docs/interfaces.md "Units"). Answers are SI either way, each conversion written in `assumptions`.'}
        conductor: {$ref: '#/components/schemas/ConductorChoice'}
        span: {$ref: '#/components/schemas/Span'}
        dampers:
          type: array
          description: Dampers on the span (ignored by the optimiser).
          items: {$ref: '#/components/schemas/DamperPlacement'}
        wind: {$ref: '#/components/schemas/Wind'}
        self_damping: {$ref: '#/components/schemas/SelfDamping'}
        limit: {$ref: '#/components/schemas/Limit'}
        modes: {$ref: '#/components/schemas/ModesSelection'}
        mesh: {$ref: '#/components/schemas/Mesh'}
        response: {$ref: '#/components/schemas/ResponseSettings'}
        search: {$ref: '#/components/schemas/Search'}

    ConductorChoice:
      description: A catalogue id or a full conductor record.
      oneOf:
        - {type: string}
        - {$ref: '#/components/schemas/ConductorData'}

    DamperChoice:
      description: A catalogue id or a full damper record.
      oneOf:
        - {type: string}
        - {$ref: '#/components/schemas/DamperData'}

    ResponseSettings:
      type: object
      description: How `POST /v1/response` computes and what it lists.
      additionalProperties: false
      properties:
        model: {type: string, enum: [travelling_wave, modal, harmonic_balance], description: 'travelling_wave (default): the judge, travelling waves between exact end models on a frequency grid; modal: damped modes of the whole span; harmonic_balance: the self-consistent distributed model at the judge''s governing frequencies (docs/physics.md §7).'}
        points: {type: integer, minimum: 2, maximum: 5000, description: Travelling-wave frequencies across the band (default 120).}
        governing: {type: integer, minimum: 1, maximum: 20, description: 'How many governing frequencies (local maxima of the worst ratio) the summary names and `detail: worst` lists; harmonic_balance: how many of the judge''s it solves (default 3).'}
        detail: {type: string, enum: [worst, all], description: 'Which resonances the answer lists: worst (default), the rows at the governing frequencies; all, every frequency row. The summary, the worst clamp, the fatigue summary and the plot read every row either way.'}

    Span:
      type: object
      description: The span's length, tension and end supports.
      required: [tension]
      oneOf:
        - {required: [length_m]}
        - {required: [length_ft]}
      additionalProperties: false
      properties:
        length_m: {type: number, exclusiveMinimum: 0, description: Distance between the suspension clamps.}
        length_ft: {type: number, exclusiveMinimum: 0, description: 'Distance between the suspension clamps, ft (`"units": "us"` only).'}
        tension: {$ref: '#/components/schemas/Tension'}
        supports: {$ref: '#/components/schemas/Supports'}
        terrain: {type: integer, minimum: 1, maximum: 4, description: 'CIGRE TB 273 terrain category: 1 open and flat with snow or water (the most exposed), 2 open flat farmland, 3 few obstacles, 4 suburbs and woodland. Sets the default `wind.turbulence_intensity` and the screening''s safe H/w; absent, the screening uses 1 and the wind is smooth.'}

    Tension:
      type: object
      description: The conductor's tension; exactly one of the three.
      additionalProperties: false
      minProperties: 1
      maxProperties: 1
      properties:
        newtons: {type: number, description: Tension in newtons.}
        rts_percent: {type: number, description: Percent of the conductor's rated tensile strength.}
        h_over_w_m: {type: number, description: Catenary parameter H/w.}
        lbf: {type: number, description: 'Tension in pounds-force (`"units": "us"` only).'}
        h_over_w_ft: {type: number, description: 'Catenary parameter H/w in feet (`"units": "us"` only).'}

    SupportKind:
      type: string
      description: How a span end is held.
      enum: [clamped, pinned]

    Supports:
      description: Both ends, or one per end (default clamped).
      oneOf:
        - {$ref: '#/components/schemas/SupportKind'}
        - {$ref: '#/components/schemas/EndSupports'}

    EndSupports:
      type: object
      description: The support of each end.
      required: [a, b]
      additionalProperties: false
      properties:
        a: {$ref: '#/components/schemas/SupportKind'}
        b: {$ref: '#/components/schemas/SupportKind'}

    DamperPlacement:
      type: object
      description: One damper on the span.
      required: [damper, end]
      oneOf:
        - {required: [distance_m]}
        - {required: [distance_ft]}
      additionalProperties: false
      properties:
        damper:
          description: 'A catalogue id, a full damper record, or a damper given by its measured IEC 61897 curve (travelling-wave judge only; docs/physics.md §3b).'
          oneOf:
            - {type: string}
            - {$ref: '#/components/schemas/DamperData'}
            - {$ref: '#/components/schemas/MeasuredDamperChoice'}
        end: {type: string, enum: [A, B], description: The span end the distance is measured from.}
        distance_m: {type: number, description: Clamp distance from that end's suspension clamp.}
        distance_ft: {type: number, description: 'Clamp distance from that end''s suspension clamp, ft (`"units": "us"` only).'}
        outer_arm: {type: string, description: Name of the arm facing the tower (default the heavier counterweight; refused for a measured damper).}
        orientation: {type: string, enum: [heavier counterweight toward the tower, heavier counterweight toward mid-span, equal counterweights], description: 'Which way round, as an optimisation result prints it: checked against `outer_arm`, or choosing the arm when `outer_arm` is absent. A result''s damper entry pastes into a case as it is.'}

    Wind:
      type: object
      description: The wind band and the wind power laws.
      additionalProperties: false
      properties:
        speed_m_s:
          type: array
          description: '[lowest, highest] wind speed (default [1, 7]).'
          items: {type: number}
          minItems: 2
          maxItems: 2
        strouhal: {type: number, description: Default 0.185.}
        turbulence_intensity: {type: number, description: Default 0.}
        travelling_wave_convention: {type: string, enum: [loop_max, energy], description: 'The amplitude the per-metre laws see on a partly travelling wave: loop_max (default) E = a⁺ + a⁻, energy E = √(2(a⁺² + a⁻²)).'}
        power_curve: {type: string, description: '`cigre` (default), `iec-61897` or a tabulated curve id.'}
        distribution: {$ref: '#/components/schemas/WindDistribution'}

    WindDistribution:
      description: Wind climate for fatigue life.
      oneOf:
        - {$ref: '#/components/schemas/WeibullDistribution'}
        - {$ref: '#/components/schemas/BinnedDistribution'}

    WeibullDistribution:
      type: object
      description: A Weibull distribution of wind speed.
      required: [weibull]
      additionalProperties: false
      properties:
        weibull: {$ref: '#/components/schemas/Weibull'}

    Weibull:
      type: object
      description: Weibull parameters of the wind speed.
      required: [shape, scale_m_s]
      additionalProperties: false
      properties:
        shape: {type: number, description: Shape parameter k.}
        scale_m_s: {type: number, description: Scale parameter c.}
        fraction: {type: number, description: 'Share of the year the wind is steady and across the line (default 1).'}

    BinnedDistribution:
      type: object
      description: Hours per year in wind speed bins.
      required: [bins]
      additionalProperties: false
      properties:
        bins:
          type: array
          items: {$ref: '#/components/schemas/WindBin'}

    WindBin:
      type: object
      description: One wind speed bin.
      required: [from_m_s, to_m_s, hours_per_year]
      additionalProperties: false
      properties:
        from_m_s: {type: number}
        to_m_s: {type: number}
        hours_per_year: {type: number}

    SelfDamping:
      type: object
      description: The conductor's self-damping law.
      additionalProperties: false
      properties:
        law: {type: string, description: 'A law id (default `kraus-hagedorn-1991`) or `foti-martinelli-2018`.'}
        k: {type: number}
        l: {type: number}
        m: {type: number}
        n: {type: number}

    Limit:
      type: object
      description: At most one of the three limits (default 150 µε peak to peak).
      additionalProperties: false
      properties:
        strain_pp_ue: {type: number, description: 'Bending strain at 89 mm from the clamp, peak to peak, µε.'}
        stress_zp_pa: {type: number, description: 'Poffenberger–Swart stress, zero to peak, Pa.'}
        endurance: {type: string, enum: [epri], description: The EPRI endurance limit for the conductor's layers.}
        at:
          type: array
          description: Which clamps count (default both).
          items: {type: string, enum: [suspension, damper]}

    ModesSelection:
      description: The N lowest modes (default 10), or every mode in a band.
      oneOf:
        - {$ref: '#/components/schemas/ModeCount'}
        - {$ref: '#/components/schemas/ModeBand'}

    ModeCount:
      type: object
      description: The N lowest modes.
      required: [count]
      additionalProperties: false
      properties:
        count: {type: integer, minimum: 1}

    ModeBand:
      type: object
      description: Every mode in a band.
      required: [from_hz, to_hz]
      additionalProperties: false
      properties:
        from_hz: {type: number}
        to_hz: {type: number}

    Mesh:
      type: object
      description: Finite element mesh settings; every field optional.
      additionalProperties: false
      properties:
        elements_per_half_wave: {type: integer}
        max_element_m: {type: number}
        top_frequency_hz: {type: number}
        messenger_elements: {type: integer}

    Search:
      type: object
      description: Optimiser search space; every field optional.
      properties:
        max_per_end: {type: integer, minimum: 0, maximum: 4, description: 'Most dampers per span end: at most 4, or the server''s lower cap (--max-dampers-per-end).'}
        distance_m:
          type: array
          description: '[min, max] clamp distance from the suspension clamp.'
          items: {type: number}
          minItems: 2
          maxItems: 2
        distance_ft:
          type: array
          description: '[min, max] clamp distance from the suspension clamp, ft (`"units": "us"` only).'
          items: {type: number}
          minItems: 2
          maxItems: 2
        min_spacing_m: {type: number}
        min_spacing_ft: {type: number, description: 'Least distance between two dampers at one end, ft (`"units": "us"` only).'}
        dampers:
          description: Candidate dampers (ids or records), or a family of mass splits.
          oneOf:
            - type: array
              items: {$ref: '#/components/schemas/DamperChoice'}
            - {$ref: '#/components/schemas/MassSplitFamily'}
        mirror_ends: {type: boolean}
        scenarios: {$ref: '#/components/schemas/Scenarios'}
        orientation: {type: string, enum: [search, heavier_outer], description: 'Which arm faces the tower: searched (default) or the heavier.'}
        margin: {type: number}
        seed: {type: integer}
        particles: {type: integer, minimum: 4, maximum: 500, description: Particle swarm size (default 24).}
        iterations: {type: integer, minimum: 1, maximum: 1000, description: Particle swarm iterations (default 25).}
        verify: {type: boolean, description: Cross-check reported designs on the modal model and the harmonic balance (default true).}

    MassSplitFamily:
      type: object
      description: Candidate dampers made from one base damper by splitting its counterweight mass.
      required: [mass_split]
      properties:
        mass_split: {$ref: '#/components/schemas/MassSplit'}

    MassSplit:
      type: object
      description: The range of total counterweight mass and of the split.
      properties:
        total_kg:
          type: array
          items: {type: number}
          minItems: 2
          maxItems: 2
        ratio:
          type: array
          description: Heavier over lighter counterweight.
          items: {type: number}
          minItems: 2
          maxItems: 2
        base: {$ref: '#/components/schemas/DamperChoice'}

    Scenarios:
      type: object
      description: Conditions every design is judged under (each list one value per scenario axis).
      properties:
        tension_rts_percent:
          type: array
          items: {type: number}
        strouhal:
          type: array
          items: {type: number}
        turbulence_intensity:
          type: array
          items: {type: number}
        self_damping:
          type: array
          items: {type: string}

    OptimisationRequest:
      description: A case (its `dampers` are ignored) with a `search`.
      allOf:
        - {$ref: '#/components/schemas/Case'}

    ImpedanceRequest:
      type: object
      description: One damper and the frequencies to drive it at.
      required: [damper]
      additionalProperties: false
      properties:
        damper: {$ref: '#/components/schemas/DamperChoice'}
        from_hz: {type: number, description: Default 5.}
        to_hz: {type: number, description: Default 100.}
        points: {type: integer, minimum: 2, maximum: 10000, description: Default 200.}

    IdentifyRequest:
      type: object
      description: A measured damper curve and what the curve cannot tell.
      required: [measured]
      additionalProperties: false
      properties:
        measured: {$ref: '#/components/schemas/MeasuredDamperData'}
        id: {type: string, description: 'Id of the identified damper; default the measured id with "-identified".'}
        arms:
          type: array
          minItems: 2
          maxItems: 2
          description: What is known of each arm, in the order of the answer's arms.
          items: {$ref: '#/components/schemas/KnownArm'}
        clamp_height_m: {type: number, description: 'Messenger axis below the conductor axis, m; default 0.05.'}
        clamp_inertia_kg_m2: {type: number, description: 'Clamp rotary inertia, kg·m²; default 0.'}
        starts: {type: integer, minimum: 1, maximum: 32, description: Local searches; default 8.}
        seed: {type: integer, minimum: 0, description: Seeds the starting points; default 1.}

    KnownArm:
      type: object
      description: One arm as a drawing gives it.
      additionalProperties: false
      properties:
        name: {type: string, description: 'Default "1" and "2".'}
        length_m: {type: number, description: 'Messenger length, m; default 0.15.'}
        mass_kg_m: {type: number, description: 'Messenger mass per metre, kg/m; default 0.75.'}

    IdentifyAnswer:
      type: object
      description: The identified damper and how well its curve fits the measured one.
      required: [damper, total_mass_kg, measured_mass_kg, fit, points, assumptions]
      properties:
        damper: {$ref: '#/components/schemas/DamperData'}
        total_mass_kg: {type: number, description: Clamp + counterweights + messengers of the identified damper.}
        measured_mass_kg: {type: number, description: The measured curve's stated mass.}
        fit: {$ref: '#/components/schemas/FitQuality'}
        points:
          type: array
          items: {$ref: '#/components/schemas/FitPoint'}
        assumptions:
          type: array
          items: {type: string}

    FitQuality:
      type: object
      description: How well the identified damper's curve matches the measured one.
      required: [rms_log_magnitude, rms_magnitude_percent, points, starts, starts_at_best, iterations, converged, at_bounds]
      properties:
        rms_log_magnitude: {type: number, description: RMS of ln|Z_fit| − ln|Z_measured|.}
        rms_magnitude_percent: {type: number, description: 'The same in percent of |Z|, 100·(e^rms − 1).'}
        rms_phase_deg: {type: number, description: RMS phase misfit over the points that gave a phase.}
        rms_resistance: {type: number, description: RMS of (Re Z_fit − Re Z_measured)/|Z_measured| over the points that gave only a power.}
        points: {type: integer}
        starts: {type: integer, description: Local searches run (the arm-exchanged restart included).}
        starts_at_best: {type: integer, description: How many of them ended at the best fit.}
        iterations: {type: integer, description: Iterations of the best search.}
        converged: {type: boolean, description: False when the best search stopped at its iteration limit.}
        at_bounds:
          type: array
          description: Fitted quantities that ended on a bound of their search range.
          items: {type: string}

    FitPoint:
      type: object
      description: One measured frequency, measured and fitted.
      required: [frequency_hz, measured, fitted, residual]
      properties:
        frequency_hz: {type: number}
        measured: {$ref: '#/components/schemas/CurveValue'}
        fitted: {$ref: '#/components/schemas/CurveValue'}
        residual: {$ref: '#/components/schemas/PointMisfit'}

    CurveValue:
      type: object
      description: 'Z at one frequency: |Z|, its phase (absent for a measured point that gave only its power) and Re Z.'
      required: [impedance_n_s_m, resistance_n_s_m]
      properties:
        impedance_n_s_m: {type: number}
        phase_deg: {type: number}
        resistance_n_s_m: {type: number}

    PointMisfit:
      type: object
      description: What the fit minimised at one point.
      required: [log_magnitude]
      properties:
        log_magnitude: {type: number, description: ln|Z_fit| − ln|Z_measured|.}
        phase_deg: {type: number, description: Phase misfit where the phase was measured.}
        resistance: {type: number, description: (Re Z_fit − Re Z_measured)/|Z_measured| where only the power was.}

    # Catalogue records (requests and answers).
    ConductorData:
      type: object
      description: 'A conductor record with the fields of data/conductors.json: either `mass_kg_m` and `ei_min_nm2`, or `layers` from which they (and the other absent mechanical fields) are computed (docs/physics.md §2a). In a `"units": "us"` case the `_in`, `_lb_ft` and `_lbf` twins replace their SI fields.'
      properties:
        id: {type: string}
        name: {type: string}
        source: {type: string}
        note: {type: string}
        origin: {type: string, readOnly: true, description: 'In catalogue listings only: `built-in`, or the user catalogue file the entry came from.'}
        diameter_m: {type: [number, 'null']}
        diameter_in: {type: [number, 'null'], description: 'Outer diameter, in (`"units": "us"` only).'}
        mass_kg_m: {type: number}
        mass_lb_ft: {type: number, description: 'Mass per length, lb/ft (`"units": "us"` only).'}
        ei_min_nm2: {type: number, description: Minimum bending stiffness (all strands slipping).}
        ei_max_nm2: {type: number}
        rts_n: {type: [number, 'null'], description: Rated tensile strength.}
        rts_lbf: {type: [number, 'null'], description: 'Rated tensile strength, lbf (`"units": "us"` only).'}
        outer_strand_diameter_m: {type: number}
        outer_strand_diameter_in: {type: number, description: 'd_a of Poffenberger–Swart, in (`"units": "us"` only).'}
        outer_strand_modulus_pa: {type: number}
        aluminium_layers: {type: integer}
        slip_curvature_alpha_per_m: {type: number}
        safe_bending_amplitude_pp_mm: {$ref: '#/components/schemas/SafeBendingAmplitudes'}
        layers:
          type: array
          description: The stranding from the core outward; the first layer is the single centre wire (count 1).
          minItems: 1
          items: {$ref: '#/components/schemas/StrandingLayer'}
        printed:
          type: object
          description: The standard's printed diameter and mass, carried for checks, not used.
          required: [diameter_mm, mass_kg_km]
          properties:
            diameter_mm: {type: number}
            mass_kg_km: {type: number}
            as_printed: {type: string}

    StrandingLayer:
      type: object
      description: One layer of a stranding.
      required: [count, wire_diameter_mm, material]
      properties:
        count: {type: integer, minimum: 1}
        wire_diameter_mm: {type: number}
        material: {type: string, enum: [al1, al3, st1a, st1b, al, '6201', steel]}

    SafeBendingAmplitudes:
      type: object
      description: Safe bending amplitude at 89 mm from the clamp, peak to peak, mm, by source.
      additionalProperties: {type: number}

    MeasuredDamperChoice:
      type: object
      description: 'A damper known by its measured point impedance Z = F/v (clamp driven vertically, θ = 0): only the travelling-wave judge takes it, with no rotation coupling.'
      required: [measured]
      additionalProperties: false
      properties:
        measured: {$ref: '#/components/schemas/MeasuredDamperData'}

    MeasuredDamperData:
      type: object
      description: An IEC 61897 damper characteristic as a test report gives it.
      required: [clamp_velocity_m_s, mass_kg, points]
      additionalProperties: false
      properties:
        id: {type: string}
        source: {type: string}
        note: {type: string}
        clamp_velocity_m_s: {type: number, description: 'Clamp velocity amplitude V of the test, m/s (0.001-10).'}
        mass_kg: {type: number, description: 'The damper''s mass, kg (reported only).'}
        points:
          type: array
          minItems: 3
          maxItems: 10000
          description: 'Frequencies strictly increasing; log|Z| and the phase are interpolated linearly in log f, and used at most 10 % in frequency past the measured range.'
          items: {$ref: '#/components/schemas/MeasuredPoint'}

    MeasuredPoint:
      type: object
      description: 'One measured point: |Z| and exactly one of phase_deg or power_w.'
      required: [frequency_hz, impedance_n_s_m]
      additionalProperties: false
      properties:
        frequency_hz: {type: number, exclusiveMinimum: 0}
        impedance_n_s_m: {type: number, exclusiveMinimum: 0, description: '|Z| = |F|/|v|, N·s/m.'}
        phase_deg: {type: number, minimum: -90, maximum: 90, description: Phase of F relative to v (a passive damper has Re Z ≥ 0).}
        power_w: {type: number, minimum: 0, description: 'Power dissipated at clamp_velocity_m_s: P = ½V² Re Z. Without a phase, the sign of Im Z follows the slope of |Z| (stated in assumptions).'}

    DamperData:
      type: object
      description: A Stockbridge damper record with the fields of data/dampers.json.
      required: [clamp_mass_kg, arms]
      properties:
        id: {type: string}
        source: {type: string}
        note: {type: string}
        origin: {type: string, readOnly: true, description: 'In catalogue listings only: `built-in`, or the user catalogue file the entry came from.'}
        clamp_height_m: {type: [number, 'null']}
        clamp_mass_kg: {type: number}
        clamp_inertia_kg_m2: {type: [number, 'null']}
        arms:
          type: array
          minItems: 2
          maxItems: 2
          items: {$ref: '#/components/schemas/DamperArm'}

    DamperArm:
      type: object
      description: One messenger arm with its counterweight.
      required: [name, length_m, ei_nm2, mass_kg_m, counterweight_kg, inertia_kg_m2]
      properties:
        name: {type: string}
        length_m: {type: number}
        ei_nm2: {type: number}
        mass_kg_m: {type: number}
        loss_factor: {type: [number, 'null']}
        counterweight_kg: {type: number}
        inertia_kg_m2: {type: number}
        cg_offset_m: {type: number}

    # Answers.
    ModesAnswer:
      type: object
      description: The modes found, the model size and the assumptions made.
      required: [modes, dofs, mesh, assumptions]
      properties:
        modes:
          type: array
          items: {$ref: '#/components/schemas/Mode'}
        dofs: {type: integer, description: Degrees of freedom of the finite element model.}
        mesh: {$ref: '#/components/schemas/MeshUsed'}
        assumptions:
          type: array
          items: {type: string}

    Mode:
      type: object
      description: One natural mode.
      required: [index, frequency_hz]
      properties:
        index: {type: integer, description: 1 for the lowest mode.}
        frequency_hz: {type: number}

    MeshUsed:
      type: object
      description: The mesh the model was built on.
      required: [elements, top_frequency_hz, elements_per_half_wave, messenger_elements]
      properties:
        elements: {type: integer}
        top_frequency_hz: {type: number}
        elements_per_half_wave: {type: integer}
        messenger_elements: {type: integer}

    ImpedanceAnswer:
      type: object
      description: The damper's impedance curve.
      required: [points, assumptions]
      properties:
        damper: {type: string, description: The catalogue id (absent for a damper record without one).}
        points:
          type: array
          items: {$ref: '#/components/schemas/ImpedancePoint'}
        assumptions:
          type: array
          items: {type: string}

    ImpedancePoint:
      type: object
      description: The impedance at one frequency.
      required: [frequency_hz, impedance_ns_m, power_w_at_0_1_m_s]
      properties:
        frequency_hz: {type: number}
        impedance_ns_m: {$ref: '#/components/schemas/Impedance'}
        power_w_at_0_1_m_s: {type: number, description: Power dissipated at a clamp velocity of 0.1 m/s.}

    Impedance:
      type: object
      description: A complex impedance as magnitude and phase.
      required: [magnitude, phase_deg]
      properties:
        magnitude: {type: number}
        phase_deg: {type: number}

    Clamp:
      type: object
      description: One clamp at one frequency.
      required: [location, kind, x_m, y_b_pp_m, stress_zp_pa, strain_zp_ue, strain_pp_ue, ratio, counted]
      properties:
        location: {type: string, description: 'e.g. `suspension A`, `damper 1 inner`.'}
        kind: {type: string, enum: [suspension, damper]}
        x_m: {type: number, description: Position of the clamp from end A.}
        y_b_pp_m: {type: number, description: 'Bending amplitude at 89 mm from the clamp, peak to peak.'}
        stress_zp_pa: {type: number, description: 'Poffenberger–Swart stress, zero to peak.'}
        strain_zp_ue: {type: number, description: 'Bending strain at 89 mm, zero to peak, µε.'}
        strain_pp_ue: {type: number, description: 'Bending strain at 89 mm, peak to peak, µε.'}
        ratio: {type: number, description: Ratio to the limit.}
        counted: {type: boolean, description: Whether this location counts toward `worst` (`limit.at`).}

    ResponseAnswer:
      type: object
      description: The summary, the resonances over the band and the worst clamp.
      required: [summary, model, detail, resonances, worst, limit, band_hz, dofs, tb273, assumptions]
      properties:
        summary: {$ref: '#/components/schemas/ResponseSummary'}
        model: {type: string, enum: [travelling_wave, modal, harmonic_balance], description: 'The model that was asked for; a span too short for the travelling-wave model is answered by the modal one (assumptions and `summary.model` say so).'}
        detail: {type: string, enum: [worst, all], description: 'Which rows `resonances` lists (`response.detail`).'}
        resonances:
          type: array
          description: 'Every frequency row (`detail: all`), or only those at `summary.governing`, in band order (`detail: worst`).'
          items: {$ref: '#/components/schemas/Resonance'}
        worst:
          description: The worst counted clamp over the band; null when nothing counted vibrates.
          oneOf:
            - {$ref: '#/components/schemas/WorstClamp'}
            - {type: 'null'}
        limit: {$ref: '#/components/schemas/LimitUsed'}
        band_hz: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        dofs: {type: integer}
        fatigue: {$ref: '#/components/schemas/Fatigue'}
        tb273: {$ref: '#/components/schemas/Tb273Screening'}
        assumptions:
          type: array
          items: {type: string}

    Tb273Screening:
      type: object
      description: 'CIGRE TB 273''s rule on the span without dampers, beside this tool''s own answer with them. The rule says whether a span needs protection; whether the dampers protect it is the energy balance''s answer (`damped`).'
      required: [source, terrain_category, terrain, terrain_given, span_parameter_ld_m_m3_kg, safe_h_over_w_m, safe_tension_n, tensions, undamped, damped]
      properties:
        source: {type: string}
        terrain_category: {type: integer, minimum: 1, maximum: 4}
        terrain: {type: string, description: The brochure's description of the category.}
        terrain_given: {type: boolean, description: 'False: the case named no terrain and category 1 was used.'}
        span_parameter_ld_m_m3_kg: {type: [number, 'null'], description: 'Span parameter L·D/m in m³/kg; null when the conductor''s diameter is unknown.'}
        safe_h_over_w_m: {type: number, description: The largest H/w the brochure accepts undamped on this terrain.}
        safe_tension_n: {type: number, description: That H/w as a horizontal tension.}
        safe_rts_percent: {type: number, description: That tension in percent of the RTS (when the RTS is known).}
        tensions:
          type: array
          description: Each scenario tension, screened.
          items: {$ref: '#/components/schemas/ScreenedTension'}
        undamped: {$ref: '#/components/schemas/UndampedVerdict'}
        damped: {$ref: '#/components/schemas/DampedAnswer'}

    ScreenedTension:
      type: object
      description: One tension against the brochure's safe H/w.
      required: [tension_n, h_over_w_m, undamped]
      properties:
        tension_n: {type: number}
        h_over_w_m: {type: number}
        rts_percent: {type: number}
        undamped: {$ref: '#/components/schemas/UndampedVerdict'}

    UndampedVerdict:
      type: string
      description: 'The brochure''s rule undamped: `within_safe_tension` (no damper needed) or `needs_dampers`.'
      enum: [within_safe_tension, needs_dampers]

    DampedAnswer:
      type: object
      description: This tool's answer on the span with its dampers.
      required: [verdict, worst_ratio, dampers]
      properties:
        verdict: {type: string, enum: [within_limit, exceeds_limit, recommended, not_protected], description: 'The answer''s own verdict: a response''s (`within_limit`, `exceeds_limit`) or an optimisation''s (`recommended`, `not_protected`).'}
        worst_ratio: {type: number, description: Worst ratio to the limit.}
        dampers: {type: integer, description: Dampers on the span in that answer.}

    Resonance:
      type: object
      description: The steady vibration at one frequency of the band.
      required: [frequency_hz, wind_speed_m_s, y_max_zp_m, wind_limited, status, clamps, dampers, power_w]
      properties:
        frequency_hz: {type: number}
        wind_speed_m_s: {type: number}
        y_max_zp_m: {type: number, description: 'Largest antinode amplitude, zero to peak.'}
        wind_limited: {type: boolean}
        reflection_abs: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: 'travelling_wave: |R_A|, |R_B|.'}
        envelope_end_mid_ratio: {type: number, description: 'travelling_wave: the larger end''s loop amplitude over mid-span''s.'}
        damper_local: {type: boolean, description: 'modal: more than half of the mode''s kinetic energy is in the dampers.'}
        status: {$ref: '#/components/schemas/ResonanceStatus'}
        clamps:
          type: array
          items: {$ref: '#/components/schemas/Clamp'}
        dampers:
          type: array
          items: {$ref: '#/components/schemas/DamperAtResonance'}
        power_w: {$ref: '#/components/schemas/PowerBalance'}

    ResonanceStatus:
      type: string
      description: How the energy balance at a frequency came out.
      enum: [converged, wind_limited, no_sustained_vibration, not_a_span_resonance]

    DamperAtResonance:
      type: object
      description: One damper at one frequency.
      required: [index, power_w, counterweight_zp_m]
      properties:
        index: {type: integer, description: The damper's number in the case (1-based).}
        power_w: {type: number, description: Power the damper dissipates.}
        counterweight_zp_m:
          type: array
          description: "Counterweight amplitude of each arm, zero to peak, in the damper's arm order."
          items: {type: number}

    PowerBalance:
      type: object
      description: The power balance at one frequency, W.
      required: [wind, self_damping, dampers]
      properties:
        wind: {type: number}
        self_damping: {type: number}
        dampers: {type: number}

    WorstClamp:
      type: object
      description: The worst counted clamp over the band.
      required: [ratio, strain_pp_ue, frequency_hz, wind_speed_m_s, location]
      properties:
        ratio: {type: number}
        strain_pp_ue: {type: number, description: 'Bending strain at 89 mm, peak to peak, µε.'}
        frequency_hz: {type: number}
        wind_speed_m_s: {type: number}
        location: {type: string}

    LimitUsed:
      type: object
      description: 'The limit used (exactly one of `strain_pp_ue`, `stress_zp_pa`, `epri_endurance`) and where it applies.'
      required: [at_suspension, at_damper]
      properties:
        strain_pp_ue: {type: number, description: 'Bending strain at 89 mm, peak to peak, µε.'}
        stress_zp_pa: {type: number, description: 'Poffenberger–Swart stress, zero to peak, Pa.'}
        epri_endurance: {$ref: '#/components/schemas/EpriEndurance'}
        at_suspension: {type: boolean, description: Suspension clamps count.}
        at_damper: {type: boolean, description: Damper clamps count.}

    EpriEndurance:
      type: object
      description: The EPRI endurance limit for the conductor.
      required: [stress_zp_pa, single_layer]
      properties:
        stress_zp_pa: {type: number, description: 'Poffenberger–Swart stress, zero to peak, Pa.'}
        single_layer: {type: boolean, description: Whether the single-layer value applies.}

    Fatigue:
      type: object
      description: With `wind.distribution`, Miner's damage per year on the CIGRE Safe Border Line.
      properties:
        curve: {type: string}
        locations:
          type: array
          items: {$ref: '#/components/schemas/LocationLife'}
        worst:
          oneOf:
            - {$ref: '#/components/schemas/LocationLife'}
            - {type: 'null'}

    ClampAt:
      type: object
      description: One clamp at one frequency.
      required: [frequency_hz, wind_speed_m_s, location, x_m, strain_pp_ue, ratio, status]
      properties:
        frequency_hz: {type: number}
        wind_speed_m_s: {type: number}
        location: {type: string, description: 'e.g. `damper 1 outer`.'}
        x_m: {type: number, description: Position of the clamp from end A.}
        strain_pp_ue: {type: number, description: 'Bending strain at 89 mm, peak to peak, µε.'}
        ratio: {type: number, description: Value over the limit.}
        status: {$ref: '#/components/schemas/ResonanceStatus'}

    ResponseSummary:
      type: object
      description: What a person reads first; built from every row, the same whatever `detail`.
      required: [model, band_hz, band_wind_speed_m_s, worst, limit_strain_pp_ue, verdict, margin, governing, span]
      properties:
        model: {type: string, enum: [travelling_wave, modal, harmonic_balance], description: The model that answered.}
        band_hz: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        band_wind_speed_m_s: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        worst:
          description: The worst counted clamp, as the answer's `worst`, with its position; null when no counted clamp is computed.
          oneOf:
            - {$ref: '#/components/schemas/ClampAt'}
            - {type: 'null'}
        limit_strain_pp_ue: {type: number, description: 'The limit as a bending strain, peak to peak (a stress limit σ as 2σ/E_a), µε.'}
        verdict: {type: string, enum: [within_limit, exceeds_limit], description: 'within_limit when the worst ratio is at most 1.'}
        margin: {type: number, description: '1 − worst ratio: the share of the limit left (negative when exceeded).'}
        governing:
          type: array
          description: 'The governing frequencies, largest ratio first (at most `response.governing`), each at its worst counted clamp.'
          items: {$ref: '#/components/schemas/ClampAt'}
        span: {$ref: '#/components/schemas/SpanSummary'}

    SpanSummary:
      type: object
      description: The case in a few fields.
      required: [conductor, conductor_name, length_m, tension_n, tension_rts_percent, dampers]
      properties:
        conductor: {type: [string, 'null'], description: Catalogue id.}
        conductor_name: {type: [string, 'null']}
        length_m: {type: number}
        tension_n: {type: number}
        tension_rts_percent: {type: [number, 'null'], description: Null without the conductor's RTS.}
        dampers:
          type: array
          items: {$ref: '#/components/schemas/DamperSummary'}

    DamperSummary:
      type: object
      description: One damper of the case.
      required: [number, damper, end, distance_m, outer_arm, outer_counterweight_kg, measured]
      properties:
        number: {type: integer, description: The damper's number in the case (1-based).}
        damper: {type: [string, 'null'], description: Catalogue id; null for a damper object without one.}
        end: {type: string, enum: [A, B]}
        distance_m: {type: number, description: 'From that end''s suspension clamp, as the case gives it.'}
        outer_arm: {type: [string, 'null'], description: The arm facing that end's tower; null for a measured damper.}
        outer_counterweight_kg: {type: [number, 'null'], description: Its counterweight; null for a measured damper.}
        measured: {type: boolean, description: 'True for a damper given by its measured curve.'}

    LocationLife:
      type: object
      description: Fatigue damage and life at one clamp.
      required: [location, damage_per_year, life_years]
      properties:
        location: {type: string}
        damage_per_year: {type: number}
        life_years: {type: [number, 'null'], description: Null for infinite life.}

    ModelRatios:
      type: object
      description: A design's worst ratio in each response model (docs/physics.md §7).
      required: [travelling_wave, nominal, modal, harmonic_balance, harmonic_above_judge]
      properties:
        travelling_wave: {type: number, description: 'The judge on the robust objective, at the report''s frequency resolution.'}
        nominal: {type: number, description: 'The judge on the design as printed: scenario tensions, band as asked.'}
        modal: {type: [number, 'null'], description: Damped modes of the whole span as printed; null with search.verify false.}
        harmonic_balance: {type: [number, 'null'], description: At the judge's governing frequencies as printed; null with search.verify false.}
        harmonic_above_judge: {type: boolean, description: 'The harmonic balance is more than 5 % above the judge: flagged, judged on it.'}

    OptimisationResult:
      type: object
      description: The recommendation (or the best design and what might change it), every count's best design and the rules of thumb.
      required: [verdict, recommended, best, alternatives, by_count, baselines, designs, robustness, scenarios, margin, distance_m, min_spacing_m, seed, evaluations, limit, assumptions]
      properties:
        verdict: {type: string, enum: [recommended, not_protected], description: '`recommended`: a design meets the limit with the margin; `not_protected`: none searched does.'}
        recommended:
          description: The fewest dampers whose judged worst ratio is at most 1 − margin; null when the verdict is not_protected.
          oneOf:
            - {$ref: '#/components/schemas/Design'}
            - {type: 'null'}
        best: {$ref: '#/components/schemas/Design'}
        alternatives:
          type: array
          description: 'With not_protected: each change that might protect the span, evaluated.'
          items: {$ref: '#/components/schemas/Alternative'}
        by_count:
          type: array
          description: The best design found for each damper count.
          items: {$ref: '#/components/schemas/Design'}
        baselines:
          type: array
          description: The rules of thumb scored on the same models.
          items: {$ref: '#/components/schemas/Baseline'}
        designs:
          type: array
          description: Every mass split the answer names, by the id to quote in a case.
          items: {$ref: '#/components/schemas/NamedDamper'}
        robustness: {$ref: '#/components/schemas/Robustness'}
        scenarios:
          type: array
          description: The label of each scenario every design is judged under.
          items: {type: string}
        margin: {type: number, description: The share of the limit a recommended design leaves.}
        distance_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: 'The [min, max] clamp distance searched.'}
        min_spacing_m: {type: number, description: Least distance between two dampers at one end.}
        seed: {type: integer, description: The seed of the search (the same seed gives the same answer).}
        evaluations: {type: integer, description: Objective evaluations made.}
        tb273: {$ref: '#/components/schemas/Tb273Screening'}
        limit: {$ref: '#/components/schemas/LimitUsed'}
        assumptions:
          type: array
          items: {type: string}

    Design:
      type: object
      description: One design as the answer prints it, installable, with its robust worst.
      required: [per_end, dampers, worst_ratio, worst, guard_worst, near_band_edge, meets_margin, ratios]
      properties:
        per_end: {$ref: '#/components/schemas/PerEnd'}
        dampers:
          type: array
          items: {$ref: '#/components/schemas/InstalledDamper'}
        worst_ratio: {type: number, description: 'Judged: the robust travelling-wave ratio, or the harmonic balance''s where it is more than 5 % above.'}
        worst:
          description: Where and when the robust worst is; null when nothing counted vibrates.
          oneOf:
            - {$ref: '#/components/schemas/WorstCase'}
            - {type: 'null'}
        guard_worst:
          description: The worst inside the wind guard (above the band's top); null when nothing counted vibrates there.
          oneOf:
            - {$ref: '#/components/schemas/WorstCase'}
            - {type: 'null'}
        near_band_edge: {type: boolean, description: The worst sits in the guard or within 2 % of a band edge.}
        meets_margin: {type: boolean, description: The judged ratio is at most 1 − margin.}
        ratios: {$ref: '#/components/schemas/ModelRatios'}

    Alternative:
      type: object
      description: A change that might protect the span, and the design it gives (the fields of a Design).
      required: [change, per_end, dampers, worst_ratio, worst, guard_worst, near_band_edge, meets_margin, ratios]
      properties:
        change: {type: string, description: 'What changes, in words.'}
        per_end: {$ref: '#/components/schemas/PerEnd'}
        dampers:
          type: array
          items: {$ref: '#/components/schemas/InstalledDamper'}
        worst_ratio: {type: number, description: Judged (see Design.worst_ratio).}
        worst:
          oneOf:
            - {$ref: '#/components/schemas/WorstCase'}
            - {type: 'null'}
        guard_worst:
          oneOf:
            - {$ref: '#/components/schemas/WorstCase'}
            - {type: 'null'}
        near_band_edge: {type: boolean}
        meets_margin: {type: boolean}
        ratios: {$ref: '#/components/schemas/ModelRatios'}

    Baseline:
      type: object
      description: A rule of thumb scored on the same models (the fields of a Design, and its name).
      required: [name, per_end, dampers, worst_ratio, worst, guard_worst, near_band_edge, meets_margin, ratios]
      properties:
        name: {type: string, description: The rule and where it puts the dampers.}
        per_end: {$ref: '#/components/schemas/PerEnd'}
        dampers:
          type: array
          items: {$ref: '#/components/schemas/InstalledDamper'}
        worst_ratio: {type: number, description: Judged (see Design.worst_ratio).}
        worst:
          oneOf:
            - {$ref: '#/components/schemas/WorstCase'}
            - {type: 'null'}
        guard_worst:
          oneOf:
            - {$ref: '#/components/schemas/WorstCase'}
            - {type: 'null'}
        near_band_edge: {type: boolean}
        meets_margin: {type: boolean}
        ratios: {$ref: '#/components/schemas/ModelRatios'}

    InstalledDamper:
      type: object
      description: A damper of a design, as it is installed.
      required: [damper, end, distance_m, outer_arm, orientation]
      properties:
        damper: {$ref: '#/components/schemas/DamperChoice'}
        end: {type: string, enum: [A, B], description: The span end the distance is measured from.}
        distance_m: {type: number, description: 'From the centre of the suspension clamp to the centre of the damper clamp, rounded to the placement step.'}
        outer_arm: {type: string, description: 'The arm toward the tower, by name.'}
        orientation:
          type: string
          description: Which way round it is installed, in words.
          enum: [heavier counterweight toward the tower, heavier counterweight toward mid-span, equal counterweights]

    WorstCase:
      type: object
      description: Where and when a design is worst on the robust objective.
      required: [ratio, scenario, tension_n, frequency_hz, wind_speed_m_s, clamp, offsets_m, in_guard]
      properties:
        ratio: {type: number}
        scenario: {type: string, description: The scenario's label.}
        tension_n: {type: number}
        frequency_hz: {type: number}
        wind_speed_m_s: {type: number}
        clamp: {type: string, description: 'The clamp as the response names it, e.g. `damper 3 outer` (dampers numbered along the span from end A).'}
        offsets_m:
          type: array
          description: 'Each damper''s offset from its printed distance in that case (positive toward mid-span), in the order of the design''s dampers.'
          items: {type: number}
        in_guard: {type: boolean, description: 'Above the band''s top, inside the guard.'}

    NamedDamper:
      type: object
      description: A mass split of a catalogue damper, by the id that builds it in a case.
      required: [id, base, arms, counterweights_kg, inertias_kg_m2]
      properties:
        id: {type: string, description: 'The id to quote: `"damper": "<id>"` in a case builds this damper.'}
        base: {type: string, description: The catalogue model it is made from.}
        arms: {type: array, items: {type: string}, minItems: 2, maxItems: 2, description: 'Arm names, in the base''s arm order.'}
        counterweights_kg: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        inertias_kg_m2: {type: array, items: {type: number}, minItems: 2, maxItems: 2}

    Robustness:
      type: object
      description: The robust objective and the rounding, as the search used them (docs/physics.md §10).
      required: [placement_tolerance_m, tension_band_n, guard_m_s, placement_step_m, mass_step_kg, placement_variants]
      properties:
        placement_tolerance_m: {type: number, description: Every damper anywhere within this of its printed distance.}
        tension_band_n: {type: number, description: Each scenario's tension anywhere within this.}
        guard_m_s: {type: number, description: The wind band's top raised by this.}
        placement_step_m: {type: number}
        mass_step_kg: {type: number}
        placement_variants: {type: integer, description: Placement variants judged per end for the largest count.}

    PerEnd:
      type: array
      description: '[dampers at end A, dampers at end B].'
      items: {type: integer}
      minItems: 2
      maxItems: 2

    # Jobs.
    JobStatus:
      type: string
      description: Where a job is in its life.
      enum: [queued, running, succeeded, failed, cancelled]

    Progress:
      type: object
      description: How far a job has got; a cancelled job keeps its last.
      required: [fraction, evaluations, best_ratio, phase]
      properties:
        fraction: {type: number, minimum: 0, maximum: 1, description: 'Share of the planned work done; it never goes back.'}
        evaluations: {type: integer, description: Objective evaluations so far.}
        best_ratio: {type: [number, 'null'], description: 'The best verified design''s robust worst ratio so far, as the answer will show it; it only improves.'}
        phase: {type: string, description: 'What the optimiser is doing, e.g. `search 2 per end`, `verification`.'}
        eta_s: {type: number, description: Seconds left at the pace so far (once there is a pace to go by).}
        best: {$ref: '#/components/schemas/BestSoFar'}
        spans:
          type: object
          description: A line job's spans and distinct computations done, of all.
          required: [done, total, tasks_done, tasks_total]
          properties:
            done: {type: integer, minimum: 0, description: Spans whose every computation has finished.}
            total: {type: integer, minimum: 1}
            tasks_done: {type: integer, minimum: 0, description: Distinct computations finished (equal spans share one).}
            tasks_total: {type: integer, minimum: 1}
            current: {type: array, items: {type: string}, description: Ids of the spans being computed now.}

    BestSoFar:
      type: object
      description: The best verified design so far, as an engineer reads it (kept by a cancelled job).
      required: [per_end, dampers, worst_ratio]
      properties:
        per_end: {$ref: '#/components/schemas/PerEnd'}
        dampers:
          type: array
          description: 'One line per damper: model, end, distance, orientation.'
          items: {type: string}
        worst_ratio: {type: number, description: Its robust worst ratio.}

    Job:
      type: object
      description: An optimisation job.
      required: [id, status, created_at, started_at, finished_at, attempts, progress, href]
      properties:
        id: {type: string}
        status: {$ref: '#/components/schemas/JobStatus'}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, 'null'], format: date-time}
        finished_at: {type: [string, 'null'], format: date-time}
        attempts: {type: integer, description: Times a worker started it (more than 1 after a restart).}
        progress:
          oneOf:
            - {$ref: '#/components/schemas/Progress'}
            - {type: 'null'}
        result:
          description: Present once succeeded.
          $ref: '#/components/schemas/OptimisationResult'
        error: {$ref: '#/components/schemas/JobError'}
        href: {type: string, description: Path of this job.}

    LineRequest:
      type: object
      description: 'A whole line: the shared settings of an optimisation and its spans (docs/interfaces.md "Line request"). Each span becomes one single-span optimisation, refused for exactly what a single span would be, its errors named `spans[i].field`.'
      required: [spans]
      additionalProperties: false
      properties:
        units: {type: string, enum: [si, us]}
        conductor: {$ref: '#/components/schemas/ConductorChoice'}
        wind: {$ref: '#/components/schemas/Wind'}
        self_damping: {$ref: '#/components/schemas/SelfDamping'}
        limit: {$ref: '#/components/schemas/Limit'}
        mesh: {$ref: '#/components/schemas/Mesh'}
        search: {$ref: '#/components/schemas/Search'}
        one_model_for_line: {type: boolean, description: 'Find the single candidate model of `search.dampers` that protects every span with the fewest dampers in total (a mass split is refused here: each span gets its own counterweights).'}
        spans:
          type: array
          minItems: 1
          maxItems: 2000
          items: {$ref: '#/components/schemas/LineSpan'}

    LineSpan:
      type: object
      description: One span of a line; `conductor` overrides the shared one (a section of another conductor).
      required: [id, tension]
      properties:
        id: {type: string, minLength: 1, maxLength: 100}
        length_m: {type: number, exclusiveMinimum: 0}
        length_ft: {type: number, exclusiveMinimum: 0}
        tension: {$ref: '#/components/schemas/Tension'}
        terrain: {type: integer, minimum: 1, maximum: 4}
        supports: {$ref: '#/components/schemas/Supports'}
        conductor: {$ref: '#/components/schemas/ConductorChoice'}

    LineResult:
      type: object
      description: A line's answer; the CSV form has one row per span with the same fields.
      required: [spans, summary, assumptions]
      properties:
        spans:
          type: array
          items: {$ref: '#/components/schemas/LineSpanRow'}
        summary: {$ref: '#/components/schemas/LineSummary'}
        one_model: {$ref: '#/components/schemas/OneModel'}
        assumptions:
          type: array
          items: {type: string}

    LineSpanRow:
      type: object
      required: [id, verdict, per_end, distances_m, dampers, worst_ratio, governing_scenario, distance_step_m]
      properties:
        id: {type: string}
        verdict: {type: string, enum: [recommended, not_protected, failed]}
        per_end: {$ref: '#/components/schemas/PerEnd'}
        distances_m:
          type: object
          description: Distances from end A's and end B's suspension clamp, m, as installed.
          required: [a, b]
          properties:
            a: {type: array, items: {type: number}}
            b: {type: array, items: {type: number}}
        dampers:
          type: array
          description: The damper model(s) of the design (a named mass split's id).
          items: {type: string}
        mass_splits:
          type: array
          items:
            type: object
            required: [id, base, counterweights_kg]
            properties:
              id: {type: string}
              base: {type: string}
              counterweights_kg: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        worst_ratio: {type: [number, 'null'], description: 'The design''s judged robust worst ratio (1 = the limit).'}
        governing_scenario: {type: [string, 'null']}
        why: {type: string, description: Why a span is not protected (or failed).}
        distance_step_m: {type: number, description: The step the distances are printed to.}

    LineSummary:
      type: object
      required: [spans, computations, protected, dampers_by_model, dampers_total, not_protected]
      properties:
        spans: {type: integer}
        computations: {type: integer, description: Distinct computations run (equal spans share one).}
        protected: {type: integer}
        dampers_by_model:
          type: object
          additionalProperties: {type: integer}
        dampers_total: {type: integer}
        not_protected:
          type: array
          items:
            type: object
            required: [id, why]
            properties:
              id: {type: string}
              why: {type: string}

    OneModel:
      type: object
      required: [chosen, total_dampers, candidates, words]
      properties:
        chosen: {type: [string, 'null']}
        total_dampers: {type: [integer, 'null']}
        candidates:
          type: array
          items:
            type: object
            required: [model, protects_every_span, total_dampers, not_protected]
            properties:
              model: {type: string}
              protects_every_span: {type: boolean}
              total_dampers: {type: integer}
              not_protected: {type: array, items: {type: string}}
        words: {type: string}

    LineJob:
      type: object
      description: A line job; as an optimisation job, with the line's answer as its result.
      required: [id, status, created_at, started_at, finished_at, attempts, progress, href]
      properties:
        id: {type: string}
        status: {$ref: '#/components/schemas/JobStatus'}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, 'null'], format: date-time}
        finished_at: {type: [string, 'null'], format: date-time}
        attempts: {type: integer}
        progress:
          oneOf:
            - {$ref: '#/components/schemas/Progress'}
            - {type: 'null'}
        result:
          description: Present once succeeded.
          $ref: '#/components/schemas/LineResult'
        error: {$ref: '#/components/schemas/JobError'}
        href: {type: string, description: 'Path of this job, `/v1/lines/{id}`.'}

    LineJobList:
      type: object
      required: [jobs, next_cursor]
      properties:
        jobs:
          type: array
          items: {$ref: '#/components/schemas/LineJob'}
        next_cursor: {type: [string, 'null']}

    JobError:
      type: object
      description: Why a job failed; present once failed.
      required: [message]
      properties:
        message: {type: string}
        status: {type: integer, description: The HTTP status the same failure has on a synchronous route.}
        errors:
          type: array
          items: {$ref: '#/components/schemas/FieldError'}

    JobList:
      type: object
      description: One page of jobs, newest first.
      required: [jobs, next_cursor]
      properties:
        jobs:
          type: array
          items: {$ref: '#/components/schemas/Job'}
        next_cursor: {type: [string, 'null'], description: Pass as `cursor` for the next page; null on the last.}
