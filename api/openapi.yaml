openapi: 3.0.3
info:
  title: slv-server
  version: 0.1.0
  description: |
    Language-conditioned robot motion (SATrRNN + RWKV joined by shared latent variables). A client
    sends an instruction and the first camera image; the server searches the shared latent
    variables (SLV) that explain them (the error regression) and then turns each camera image and
    joint reading into the next joint targets.

    Images are PNG or JPEG of any size, resized to the model's input: base64 strings (or data
    URLs) in JSON bodies, or files in multipart/form-data bodies, where `joints` and `er` are JSON
    text. Joints are in the robot's units: radians for the arm, metres of finger opening for the
    gripper. Points are pixels of the model's image, (0, 0) its top-left corner.

    Every error is `{"error": {"code", "message"}}`. When an API key is set, the `/v1` routes need
    `Authorization: Bearer <key>`.
servers:
  - url: http://127.0.0.1:8080
paths:
  /v2/health/live:
    get:
      operationId: live
      tags: [health]
      summary: 200 while the process runs; never depends on the model.
      responses:
        '200': {description: Live (empty body).}
  /v2/health/ready:
    get:
      operationId: ready
      tags: [health]
      summary: 200 when the model is loaded and the server is not draining.
      responses:
        '200': {description: Ready (empty body).}
        '503': {description: Loading or draining (empty body).}
  /v2:
    get:
      operationId: server-metadata
      tags: [metadata]
      responses:
        '200':
          description: Server metadata (Open Inference Protocol v2).
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ServerMetadata'}
  /v2/models/{name}:
    get:
      operationId: model-metadata
      tags: [metadata]
      parameters:
        - {name: name, in: path, required: true, schema: {type: string}}
      responses:
        '200':
          description: Model metadata (Open Inference Protocol v2).
          content:
            application/json:
              schema: {$ref: '#/components/schemas/ModelMetadata'}
        '404': {$ref: '#/components/responses/Error'}
  /metrics:
    get:
      operationId: metrics
      tags: [metadata]
      responses:
        '200':
          description: Prometheus text format 0.0.4.
          content:
            text/plain:
              schema: {type: string}
  /openapi.yaml:
    get:
      operationId: openapi
      tags: [metadata]
      responses:
        '200':
          description: This document.
          content:
            application/yaml:
              schema: {type: string}
  /v1/sessions:
    post:
      operationId: create-session
      tags: [sessions]
      summary: Error regression on the first image, then a server-held session.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/RegressRequest'}
          multipart/form-data:
            schema: {$ref: '#/components/schemas/RegressForm'}
      responses:
        '201':
          description: The session; its URL is in the Location header.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Session'}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '411': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Busy'}
        '500': {$ref: '#/components/responses/Error'}
  /v1/sessions/{id}:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string, pattern: '^[0-9a-f]{32}$'}}
    get:
      operationId: get-session
      tags: [sessions]
      responses:
        '200':
          description: What the session was created with, and its steps so far.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionInfo'}
        '401': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '500': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Busy'}
    delete:
      operationId: delete-session
      tags: [sessions]
      responses:
        '204': {description: Deleted.}
        '401': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '500': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Busy'}
  /v1/sessions/{id}/step:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string, pattern: '^[0-9a-f]{32}$'}}
    post:
      operationId: step-session
      tags: [sessions]
      summary: The next joint targets from the current image and joints. Steps of one session run one at a time.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/StepRequest'}
          multipart/form-data:
            schema: {$ref: '#/components/schemas/StepForm'}
      responses:
        '200':
          description: The step.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SessionStep'}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '404': {$ref: '#/components/responses/Error'}
        '411': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Busy'}
        '500': {$ref: '#/components/responses/Error'}
  /v1/regress:
    post:
      operationId: regress
      tags: [stateless]
      summary: Error regression; the episode state comes back as a blob instead of a session.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/RegressRequest'}
          multipart/form-data:
            schema: {$ref: '#/components/schemas/RegressForm'}
      responses:
        '200':
          description: The regression and the state blob for the first step.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/StatelessRegression'}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '411': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Busy'}
        '500': {$ref: '#/components/responses/Error'}
  /v1/step:
    post:
      operationId: step
      tags: [stateless]
      summary: One step with the state blob carried by the client; any replica with the same model and state key can serve it.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/StatelessStepRequest'}
          multipart/form-data:
            schema: {$ref: '#/components/schemas/StatelessStepForm'}
      responses:
        '200':
          description: The step and the next state blob.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/StatelessStep'}
        '400': {$ref: '#/components/responses/Error'}
        '401': {$ref: '#/components/responses/Error'}
        '409': {$ref: '#/components/responses/Error'}
        '411': {$ref: '#/components/responses/Error'}
        '413': {$ref: '#/components/responses/Error'}
        '415': {$ref: '#/components/responses/Error'}
        '503': {$ref: '#/components/responses/Busy'}
        '500': {$ref: '#/components/responses/Error'}
components:
  responses:
    Error:
      description: |
        An error. Codes: invalid_json, invalid_field, missing_field, unknown_field,
        invalid_base64, invalid_image, invalid_request, invalid_state, bad_request (400, the last
        for what the HTTP layer cannot read); unauthorized (401);
        not_found, session_not_found, model_not_found (404); state_model_mismatch (409, a state
        blob of another model version); length_required (411); payload_too_large,
        image_too_large (413); unsupported_media_type, unsupported_encoding (415);
        internal (500); overloaded, draining, not_ready (503, with Retry-After).
      content:
        application/json:
          schema: {$ref: '#/components/schemas/Error'}
    Busy:
      description: Overloaded, draining or still loading; retry after Retry-After seconds.
      headers:
        Retry-After: {schema: {type: integer}}
      content:
        application/json:
          schema: {$ref: '#/components/schemas/Error'}
  schemas:
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [code, message]
          properties:
            code: {type: string}
            message: {type: string}
    ServerMetadata:
      type: object
      required: [name, version, extensions]
      properties:
        name: {type: string}
        version: {type: string}
        extensions: {type: array, items: {type: string}}
    Tensor:
      type: object
      required: [name, datatype, shape]
      properties:
        name: {type: string}
        datatype: {type: string}
        shape: {type: array, items: {type: integer}}
    ModelMetadata:
      type: object
      required: [name, platform, ready]
      properties:
        name: {type: string}
        platform: {type: string}
        ready: {type: boolean}
        versions: {type: array, items: {type: string}}
        inputs: {type: array, items: {$ref: '#/components/schemas/Tensor'}}
        outputs: {type: array, items: {$ref: '#/components/schemas/Tensor'}}
        image_size: {type: integer}
    Joints:
      type: array
      description: One value per joint, finite, within the model's joint range widened by its own width on either side.
      items: {type: number}
    Image:
      type: string
      description: PNG or JPEG as base64 (or a data URL).
    ErOptions:
      type: object
      additionalProperties: false
      properties:
        iterations:
          type: integer
          minimum: 0
          maximum: 100
          description: Per run; times the runs (zero and each of starts) at most 100.
        learning_rate: {type: number, exclusiveMinimum: true, minimum: 0, maximum: 1}
        max_gradient_norm: {type: number, minimum: 0, maximum: 1000}
        token_loss_cap:
          type: number
          minimum: 0
          maximum: 1000
          description: >-
            Each token of the instruction counts at most this many nats in the regression's
            language term, with no gradient above it; 0 counts every token in full, as the paper.
        starts:
          type: array
          maxItems: 4
          description: >-
            SLVs the regression also starts from, besides zero; the run with the lowest final
            loss is kept. The bundle's default is each task's mean training SLV; [] is the
            paper's regression, from zero only.
          items: {type: array, items: {type: number, minimum: -100, maximum: 100}}
    RegressRequest:
      type: object
      additionalProperties: false
      required: [instruction, image, joints]
      properties:
        instruction: {type: string, minLength: 1, maxLength: 500}
        image: {$ref: '#/components/schemas/Image'}
        joints: {$ref: '#/components/schemas/Joints'}
        mask_b: {$ref: '#/components/schemas/Image'}
        mask_c: {$ref: '#/components/schemas/Image'}
        er: {$ref: '#/components/schemas/ErOptions'}
    RegressForm:
      type: object
      required: [instruction, image, joints]
      properties:
        instruction: {type: string}
        image: {type: string, format: binary}
        joints: {type: string, description: The JSON array as text.}
        mask_b: {type: string, format: binary}
        mask_c: {type: string, format: binary}
        er: {type: string, description: The JSON object as text.}
    StepRequest:
      type: object
      additionalProperties: false
      required: [image, joints]
      properties:
        image: {$ref: '#/components/schemas/Image'}
        joints: {$ref: '#/components/schemas/Joints'}
        mask_b: {$ref: '#/components/schemas/Image'}
        mask_c: {$ref: '#/components/schemas/Image'}
    StepForm:
      type: object
      required: [image, joints]
      properties:
        image: {type: string, format: binary}
        joints: {type: string}
        mask_b: {type: string, format: binary}
        mask_c: {type: string, format: binary}
    StatelessStepRequest:
      type: object
      additionalProperties: false
      required: [state, image, joints]
      properties:
        state: {type: string, description: The blob of the last regress or step answer.}
        image: {$ref: '#/components/schemas/Image'}
        joints: {$ref: '#/components/schemas/Joints'}
        mask_b: {$ref: '#/components/schemas/Image'}
        mask_c: {$ref: '#/components/schemas/Image'}
    StatelessStepForm:
      allOf:
        - {$ref: '#/components/schemas/StepForm'}
        - type: object
          required: [state]
          properties:
            state: {type: string}
    Points:
      type: array
      description: Six attention points, [x, y] in pixels of the model's image.
      minItems: 6
      maxItems: 6
      items: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
    Regression:
      type: object
      required: [slv, er, attention_points, decoded_instruction, masks, timings_ms, model_version]
      properties:
        slv: {type: array, items: {type: number}}
        er:
          type: object
          required: [iterations, loss, point_loss, language_loss, start_losses, start]
          properties:
            iterations: {type: integer}
            loss: {type: array, items: {type: number}, description: 'Of the run kept: before each update, then after the last.'}
            point_loss: {type: array, items: {type: number}}
            language_loss: {type: array, items: {type: number}}
            start_losses: {type: array, items: {type: number}, description: 'The final loss of the run from each start: zero first, then each of er.starts.'}
            start: {type: integer, description: 'The index in start_losses of the run kept, the lowest.'}
        attention_points: {$ref: '#/components/schemas/Points'}
        decoded_instruction: {type: string, description: 'The instruction the SLV stands for, decoded greedily.'}
        masks:
          type: object
          required: [source, rule]
          properties:
            source: {type: string, enum: [predicted, client]}
            rule: {type: string, enum: [named colours, single region, one cube unseen, largest regions, no region, client]}
        timings_ms: {type: object, additionalProperties: {type: number}}
        model_version: {type: string, description: SHA-256 of the model's weights.}
    StatelessRegression:
      allOf:
        - {$ref: '#/components/schemas/Regression'}
        - type: object
          required: [state]
          properties:
            state: {type: string, description: The blob for the first step.}
    Session:
      allOf:
        - {$ref: '#/components/schemas/Regression'}
        - type: object
          required: [session_id]
          properties:
            session_id: {type: string}
    SessionInfo:
      allOf:
        - {$ref: '#/components/schemas/Session'}
        - type: object
          required: [steps, instruction]
          properties:
            steps: {type: integer}
            instruction: {type: string}
    Step:
      type: object
      description: >-
        joint_targets are the model's prediction of the next measured joints, denormalised
        (radians, and the gripper's finger opening in m). A hand closed on an object measures the
        object's width however hard it squeezes, so a client turns the gripper's value into a
        command, fully open or fully closed with hysteresis, and gives the model its last
        predicted opening as the gripper's joint, as slv-sim does (docs/simulator.md).
      required: [joint_targets, predicted_points, attention_points, step, timings_ms]
      properties:
        joint_targets: {$ref: '#/components/schemas/Joints'}
        predicted_points: {$ref: '#/components/schemas/Points'}
        attention_points: {$ref: '#/components/schemas/Points'}
        step: {type: integer, description: "This step's index in the episode, from 0."}
        timings_ms: {type: object, additionalProperties: {type: number}}
    SessionStep:
      allOf:
        - {$ref: '#/components/schemas/Step'}
        - type: object
          required: [session_id]
          properties:
            session_id: {type: string}
    StatelessStep:
      allOf:
        - {$ref: '#/components/schemas/Step'}
        - type: object
          required: [state]
          properties:
            state: {type: string}
