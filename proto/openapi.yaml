openapi: 3.1.0
info:
  title: camdepthd
  version: 1.0.0
  summary: Camera-aware single-view depth over HTTP.
  description: |
    Send one RGB image and the intrinsics of the camera that took it; get metric inverse depth,
    depth, confidence, surface normals, a point cloud or a preview back, at the image's own
    size and pixel grid.

    Intrinsics are in pixels of the image sent, with continuous pixel coordinates: pixel `i`
    covers `[i, i+1)`, its centre is `i + 0.5`, so the centre of a 640-pixel-wide image is
    `cx = 320`. Normals and points are in the camera frame: x right, y down, z forward.

    PNG encodings store `value * scale` as 16-bit integers (saturating at 65535):
    inverse depth in 0.001 1/m steps (scale 1000), depth in millimetres (scale 1000, 0 = no
    depth), confidence * 65535, normals as `(n + 1) / 2 * 65535` in RGB. EXR encodings are
    uncompressed float32 in the output's unit (depth has +inf where there is no depth). Each output of a
    JSON response states its format, unit and scale.

    Limits (`GET /v1/model`): a body over `max_body_bytes`, or an image over `max_pixels` or
    `max_side` (for PNG and JPEG checked on the size the header declares, before decoding),
    gets 413.

    Connections (`deploy/camdepthd.conf`): on any path, a request that does not arrive whole
    within `request_timeout_s` of its first byte gets 408 (`request-timeout`), a header over
    `max_header_bytes` gets 431 (`header-too-large`), and a connection beyond
    `max_connections` (or `max_connections_per_client` from one address) gets 503
    (`too-many-connections`) with `Retry-After` before its request is read; each then closes.
    A body that finds no room under `max_upload_bytes` within its deadline gets 503
    (`uploads-full`). Past `max_request_rate_per_client` requests a second from one address,
    a request gets 429 (`rate-limited`) with `Retry-After` (the health probes are exempt).
    The responses below list these for the predict paths.

    When a bearer token is configured, `/v1/predict`, `/predict` and `/v1/model` need
    `Authorization: Bearer <token>`; the health probes and `/metrics` do not.
  license:
    name: see the repository
servers:
  - url: http://127.0.0.1:8080
security:
  - {}
  - bearer: []
paths:
  /v1/predict:
    post:
      operationId: predict
      summary: Depth, confidence and normals for one image.
      parameters:
        - $ref: "#/components/parameters/Deadline"
        - $ref: "#/components/parameters/RequestId"
        - $ref: "#/components/parameters/Accept"
      requestBody:
        required: true
        content:
          multipart/form-data:
            schema:
              $ref: "#/components/schemas/PredictForm"
          application/json:
            schema:
              $ref: "#/components/schemas/PredictJson"
      responses:
        "200":
          $ref: "#/components/responses/Prediction"
        "400":
          $ref: "#/components/responses/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "406":
          $ref: "#/components/responses/Problem"
        "408":
          $ref: "#/components/responses/Problem"
        "413":
          $ref: "#/components/responses/Problem"
        "415":
          $ref: "#/components/responses/Problem"
        "422":
          $ref: "#/components/responses/Problem"
        "429":
          $ref: "#/components/responses/RateLimited"
        "503":
          $ref: "#/components/responses/Unavailable"
        "504":
          $ref: "#/components/responses/Problem"
        "500":
          $ref: "#/components/responses/Problem"
  /predict:
    post:
      operationId: predictAlias
      summary: The same as POST /v1/predict (the name robots use).
      parameters:
        - $ref: "#/components/parameters/Deadline"
        - $ref: "#/components/parameters/RequestId"
        - $ref: "#/components/parameters/Accept"
      requestBody:
        required: true
        content:
          multipart/form-data:
            schema:
              $ref: "#/components/schemas/PredictForm"
          application/json:
            schema:
              $ref: "#/components/schemas/PredictJson"
      responses:
        "200":
          $ref: "#/components/responses/Prediction"
        "400":
          $ref: "#/components/responses/Problem"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "406":
          $ref: "#/components/responses/Problem"
        "408":
          $ref: "#/components/responses/Problem"
        "413":
          $ref: "#/components/responses/Problem"
        "415":
          $ref: "#/components/responses/Problem"
        "422":
          $ref: "#/components/responses/Problem"
        "429":
          $ref: "#/components/responses/RateLimited"
        "503":
          $ref: "#/components/responses/Unavailable"
        "504":
          $ref: "#/components/responses/Problem"
        "500":
          $ref: "#/components/responses/Problem"
  /v1/model:
    get:
      operationId: model
      summary: The model served, its working resolution and the limits.
      responses:
        "200":
          description: Model metadata.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/ModelInfo"
        "401":
          $ref: "#/components/responses/Unauthorized"
        "429":
          $ref: "#/components/responses/RateLimited"
        "503":
          $ref: "#/components/responses/Unavailable"
  /v1/health/live:
    get:
      operationId: live
      summary: The process is up and answering HTTP.
      security:
        - {}
      responses:
        "200":
          description: Alive.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Health"
  /v1/health/ready:
    get:
      operationId: ready
      summary: Ready once the kernels are built and a warm-up inference ran; 503 before that
        and while shutting down.
      security:
        - {}
      responses:
        "200":
          description: Ready to serve predictions.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/Health"
        "503":
          $ref: "#/components/responses/Unavailable"
  /metrics:
    get:
      operationId: metrics
      summary: Prometheus metrics in the text exposition format.
      description: |
        camdepth_http_requests_total{endpoint,status}, camdepth_http_request_duration_seconds
        {endpoint} (histogram), camdepth_inference_duration_seconds (histogram, one batch),
        camdepth_queue_wait_seconds (histogram), camdepth_batch_size (histogram),
        camdepth_queue_depth, camdepth_ready, camdepth_device_info{worker,device},
        camdepth_http_connections_open, camdepth_http_connections_total{outcome},
        camdepth_http_request_timeouts_total, camdepth_http_rate_limited_total.
      security:
        - {}
      responses:
        "200":
          description: Metrics.
          content:
            text/plain:
              schema:
                type: string
        "429":
          $ref: "#/components/responses/RateLimited"
  /:
    get:
      operationId: viewer
      summary: A web page to look at depth (self-contained, no other origin).
      description: Pick or drop an image, give its intrinsics (presets, a field of view, or the
        focal length of its EXIF), and see the depth with a scale bar in metres, confidence,
        normals and a point cloud; download EXR, PNG and PLY. It calls /v1/model,
        /v2/models/camdepth/infer and /v1/predict.
      security:
        - {}
      responses:
        "200":
          description: The page.
          headers:
            Content-Security-Policy:
              schema:
                type: string
          content:
            text/html:
              schema:
                type: string
  /v2:
    get:
      operationId: v2Server
      summary: "Open Inference Protocol (KServe v2): the server's metadata."
      security:
        - {}
      responses:
        "200":
          description: The server's name, version and protocol extensions.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/V2ServerMetadata"
        "429":
          $ref: "#/components/responses/RateLimited"
  /v2/health/live:
    get:
      operationId: v2Live
      summary: "Open Inference Protocol: 200 (empty body) while the process answers HTTP."
      security:
        - {}
      responses:
        "200":
          $ref: "#/components/responses/V2HealthTrue"
  /v2/health/ready:
    get:
      operationId: v2Ready
      summary: "Open Inference Protocol: 200 once ready (as /v1/health/ready), else 400, as the
        protocol has it; both with an empty body."
      security:
        - {}
      responses:
        "200":
          $ref: "#/components/responses/V2HealthTrue"
        "400":
          $ref: "#/components/responses/V2HealthFalse"
  /v2/models/camdepth:
    get:
      operationId: v2Model
      summary: "Open Inference Protocol: the model's metadata, its input and output tensors."
      responses:
        "200":
          description: The model camdepth.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/V2ModelMetadata"
        "401":
          $ref: "#/components/responses/V2Unauthorized"
        "429":
          $ref: "#/components/responses/RateLimited"
        "503":
          $ref: "#/components/responses/V2Unavailable"
  /v2/models/camdepth/ready:
    get:
      operationId: v2ModelReady
      summary: "Open Inference Protocol: 200 once the model is ready, else 400; empty bodies."
      security:
        - {}
      responses:
        "200":
          $ref: "#/components/responses/V2HealthTrue"
        "400":
          $ref: "#/components/responses/V2HealthFalse"
  /v2/models/camdepth/infer:
    post:
      operationId: v2Infer
      summary: "Open Inference Protocol: inverse depth, confidence and normals of N images."
      description: |
        Inputs: `image`, UINT8 `[N,H,W,3]` (RGB, row-major) or BYTES `[N]` of encoded images
        (PNG, JPEG, ... of one size), and `intrinsics`, FP32 `[N,4]` (fx, fy, cx, cy in pixels
        of the image, pixel centres at i + 0.5). N is at most max_batch (`GET /v1/model`).
        Outputs (all three unless `outputs` names some): `inverse_depth` FP32 `[N,H,W]` (1/m),
        `confidence` FP32 `[N,H,W]` (0..1), `normals` FP32 `[N,H,W,3]` (camera frame, x right,
        y down, z forward).

        Tensors are JSON `data` (flat or nested, row-major; BYTES elements as base64 strings)
        or, with the binary tensor data extension, bytes after the JSON header: the header's
        length is `Inference-Header-Content-Length`, each binary input says its
        `parameters.binary_data_size`, in the order of `inputs` (BYTES elements: a 4-byte
        little-endian length, then the bytes; numbers little-endian). An output with
        `parameters.binary_data: true` (or every output, with the request's
        `parameters.binary_data_output: true`) comes the same way: the response is then
        `application/octet-stream`, its JSON header as long as its
        `Inference-Header-Content-Length`, the tensors' float32 bytes after it in the order of
        `outputs`.

        Errors are `{"error": "..."}`, except those the HTTP layer answers before the request
        is read (a body over max_body_bytes, 413; the connection limits; the rate limit), which
        are problems as on every path.
      parameters:
        - $ref: "#/components/parameters/Deadline"
        - $ref: "#/components/parameters/RequestId"
        - name: Inference-Header-Content-Length
          in: header
          description: The length of the JSON header when binary tensors follow it.
          schema:
            type: integer
            minimum: 0
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: "#/components/schemas/V2InferRequest"
          application/octet-stream:
            schema:
              type: string
              format: binary
              description: The JSON header (V2InferRequest), then the binary tensors.
      responses:
        "200":
          description: The output tensors.
          content:
            application/json:
              schema:
                $ref: "#/components/schemas/V2InferResponse"
            application/octet-stream:
              schema:
                type: string
                format: binary
                description: The JSON header (V2InferResponse), then the binary tensors.
        "400":
          $ref: "#/components/responses/V2Error"
        "401":
          $ref: "#/components/responses/V2Unauthorized"
        "413":
          description: The body is over max_body_bytes (a problem), or an image is over
            max_pixels or max_side.
          content:
            application/problem+json:
              schema:
                $ref: "#/components/schemas/Problem"
            application/json:
              schema:
                $ref: "#/components/schemas/V2Error"
        "422":
          $ref: "#/components/responses/V2Error"
        "429":
          $ref: "#/components/responses/RateLimited"
        "503":
          $ref: "#/components/responses/V2Unavailable"
        "504":
          $ref: "#/components/responses/V2Error"
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
  parameters:
    Deadline:
      name: X-Deadline-Ms
      in: header
      description: Lowers the request's deadline (milliseconds from its arrival) below the
        configured default; a request not answered by then gets 504.
      schema:
        type: integer
        minimum: 1
    RequestId:
      name: X-Request-Id
      in: header
      description: Echoed in the response header, the JSON body and the log line; made up when
        absent.
      schema:
        type: string
        maxLength: 128
    Accept:
      name: Accept
      in: header
      description: application/json (the default), or exactly one of image/x-exr, image/png,
        application/vnd.ply with exactly one output to get that file as the whole body.
      schema:
        type: string
  headers:
    RetryAfter:
      description: Seconds to wait before retrying.
      schema:
        type: integer
        minimum: 1
    RequestId:
      schema:
        type: string
    ServerTiming:
      description: "queue, inference and total durations in milliseconds (queue;dur=...)."
      schema:
        type: string
  responses:
    Prediction:
      description: The requested outputs, as JSON or, with a file media type in Accept, as that
        one file.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
        Server-Timing:
          $ref: "#/components/headers/ServerTiming"
      content:
        application/json:
          schema:
            $ref: "#/components/schemas/Prediction"
        image/x-exr:
          schema:
            type: string
            contentMediaType: image/x-exr
        image/png:
          schema:
            type: string
            contentMediaType: image/png
        application/vnd.ply:
          schema:
            type: string
            contentMediaType: application/vnd.ply
    Problem:
      description: An RFC 9457 problem.
      headers:
        X-Request-Id:
          $ref: "#/components/headers/RequestId"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Unauthorized:
      description: The bearer token is missing or wrong.
      headers:
        WWW-Authenticate:
          schema:
            type: string
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    RateLimited:
      description: Over max_request_rate_per_client requests a second from this address.
      headers:
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    Unavailable:
      description: The queue is full, the model is not ready yet, or the service is shutting down.
      headers:
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/problem+json:
          schema:
            $ref: "#/components/schemas/Problem"
    V2Error:
      description: An Open Inference Protocol error.
      content:
        application/json:
          schema:
            $ref: "#/components/schemas/V2Error"
    V2Unauthorized:
      description: The bearer token is missing or wrong.
      headers:
        WWW-Authenticate:
          schema:
            type: string
      content:
        application/json:
          schema:
            $ref: "#/components/schemas/V2Error"
    V2Unavailable:
      description: The queue is full, the model is not ready yet, or the service is shutting down.
      headers:
        Retry-After:
          $ref: "#/components/headers/RetryAfter"
      content:
        application/json:
          schema:
            $ref: "#/components/schemas/V2Error"
    V2HealthTrue:
      description: True (an empty body).
      content:
        text/plain:
          schema:
            type: string
            maxLength: 0
    V2HealthFalse:
      description: False (an empty body).
      content:
        text/plain:
          schema:
            type: string
            maxLength: 0
  schemas:
    V2Error:
      type: object
      required: [error]
      properties:
        error:
          type: string
    V2ServerMetadata:
      type: object
      required: [name, version, extensions]
      properties:
        name:
          type: string
        version:
          type: string
        extensions:
          type: array
          items:
            type: string
    V2TensorMetadata:
      type: object
      required: [name, datatype, shape]
      properties:
        name:
          type: string
        datatype:
          type: string
        shape:
          type: array
          items:
            type: integer
            minimum: -1
    V2ModelMetadata:
      type: object
      required: [name, versions, platform, inputs, outputs]
      properties:
        name:
          const: camdepth
        versions:
          type: array
          items:
            type: string
        platform:
          type: string
        inputs:
          type: array
          items:
            $ref: "#/components/schemas/V2TensorMetadata"
        outputs:
          type: array
          items:
            $ref: "#/components/schemas/V2TensorMetadata"
    V2InferRequest:
      type: object
      required: [inputs]
      properties:
        id:
          type: string
        parameters:
          type: object
          properties:
            binary_data_output:
              type: boolean
        inputs:
          type: array
          items:
            type: object
            required: [name, shape, datatype]
            properties:
              name:
                enum: [image, intrinsics]
              shape:
                type: array
                items:
                  type: integer
                  minimum: 1
              datatype:
                enum: [UINT8, BYTES, FP32]
              parameters:
                type: object
                properties:
                  binary_data_size:
                    type: integer
                    minimum: 0
              data:
                type: array
        outputs:
          type: array
          items:
            type: object
            required: [name]
            properties:
              name:
                enum: [inverse_depth, confidence, normals]
              parameters:
                type: object
                properties:
                  binary_data:
                    type: boolean
    V2InferResponse:
      type: object
      required: [model_name, outputs]
      properties:
        model_name:
          const: camdepth
        model_version:
          type: string
        id:
          type: string
        outputs:
          type: array
          items:
            type: object
            required: [name, datatype, shape]
            properties:
              name:
                enum: [inverse_depth, confidence, normals]
              datatype:
                const: FP32
              shape:
                type: array
                minItems: 3
                maxItems: 4
                items:
                  type: integer
                  minimum: 1
              parameters:
                type: object
                required: [binary_data_size]
                properties:
                  binary_data_size:
                    type: integer
                    minimum: 0
              data:
                type: array
                items:
                  type: number
    OutputName:
      type: string
      enum: [inverse_depth, depth, confidence, normals, points, preview]
      description: |
        inverse_depth 1/m; depth m; confidence in [0, 1]; normals unit vectors; points a binary
        little-endian PLY (float x, y, z in metres, uchar red, green, blue) of every pixel with
        a depth; preview a colour-mapped 8-bit PNG of inverse depth (near is warm).
    Format:
      type: string
      enum: [exr, png]
      default: exr
      description: The encoding of the maps; points are always PLY and preview always PNG.
    PredictForm:
      type: object
      description: |
        multipart/form-data. Give f, or fx and fy. Unknown fields are rejected (400).
        outputs defaults to inverse_depth,confidence,normals.
      required: [image, cx, cy]
      additionalProperties: false
      properties:
        image:
          type: string
          contentMediaType: application/octet-stream
          description: PNG, JPEG, TIFF, EXR or anything else OpenCV decodes; 8 or 16 bit; gray,
            RGB or RGBA.
        f:
          type: number
        fx:
          type: number
        fy:
          type: number
        cx:
          type: number
        cy:
          type: number
        outputs:
          type: string
          description: Comma-separated output names.
          examples: ["inverse_depth,confidence,normals"]
        format:
          $ref: "#/components/schemas/Format"
    IntrinsicsIn:
      type: object
      additionalProperties: false
      required: [cx, cy]
      properties:
        f:
          type: number
          exclusiveMinimum: 0
        fx:
          type: number
          exclusiveMinimum: 0
        fy:
          type: number
          exclusiveMinimum: 0
        cx:
          type: number
        cy:
          type: number
      oneOf:
        - required: [f]
        - required: [fx, fy]
    PredictJson:
      type: object
      additionalProperties: false
      required: [image, intrinsics]
      properties:
        image:
          type: string
          contentEncoding: base64
        intrinsics:
          $ref: "#/components/schemas/IntrinsicsIn"
        outputs:
          type: array
          minItems: 1
          items:
            $ref: "#/components/schemas/OutputName"
        format:
          $ref: "#/components/schemas/Format"
    Intrinsics:
      type: object
      additionalProperties: false
      required: [fx, fy, cx, cy]
      properties:
        fx:
          type: number
        fy:
          type: number
        cx:
          type: number
        cy:
          type: number
    EncodedOutput:
      type: object
      additionalProperties: false
      required: [format, media_type, unit, scale, width, height, data]
      properties:
        format:
          type: string
          enum: [exr, png, ply]
        media_type:
          type: string
          enum: [image/x-exr, image/png, application/vnd.ply]
        unit:
          type: string
          enum: ["1/m", "m", "1", ""]
        scale:
          type: number
          description: PNG stores value * scale (normals (n + 1) / 2 * 65535, scale 32767.5);
            1 for EXR, PLY and the preview.
        width:
          type: integer
          minimum: 1
        height:
          type: integer
          minimum: 1
        data:
          type: string
          contentEncoding: base64
    Prediction:
      type: object
      additionalProperties: false
      required: [request_id, model, device, image, intrinsics, network_input, batch_size,
        outputs, timings]
      properties:
        request_id:
          type: string
        model:
          type: object
          additionalProperties: false
          required: [id, version]
          properties:
            id:
              type: string
            version:
              type: string
        device:
          type: string
        image:
          type: object
          additionalProperties: false
          required: [width, height]
          properties:
            width:
              type: integer
              minimum: 1
            height:
              type: integer
              minimum: 1
        intrinsics:
          type: object
          additionalProperties: false
          required: [received, network]
          properties:
            received:
              $ref: "#/components/schemas/Intrinsics"
            network:
              $ref: "#/components/schemas/Intrinsics"
              description: As the network used them, after resizing to the working resolution.
        network_input:
          type: object
          additionalProperties: false
          required: [width, height, padded_width, padded_height]
          properties:
            width:
              type: integer
            height:
              type: integer
            padded_width:
              type: integer
            padded_height:
              type: integer
        batch_size:
          type: integer
          minimum: 1
          description: |
            Requests that ran in the same network pass as this one (itself included). Requests
            of one scheduler batch whose images fill the network input differently run as
            separate passes, and each reports its own.
        outputs:
          type: object
          minProperties: 1
          propertyNames:
            $ref: "#/components/schemas/OutputName"
          additionalProperties:
            $ref: "#/components/schemas/EncodedOutput"
        timings:
          type: object
          additionalProperties: false
          required: [queue_seconds, inference_seconds, total_seconds]
          properties:
            queue_seconds:
              type: number
              minimum: 0
            inference_seconds:
              type: number
              minimum: 0
            total_seconds:
              type: number
              minimum: 0
    ModelInfo:
      type: object
      additionalProperties: false
      required: [id, version, architecture, working_resolution, limits, outputs, formats,
        devices]
      properties:
        id:
          type: string
        version:
          type: string
        architecture:
          type: object
          additionalProperties: false
          required: [name, parameters, camconv, levels, focal_normalization, size_multiple]
          properties:
            name:
              type: string
            parameters:
              type: integer
            camconv:
              type: boolean
            levels:
              type: integer
            focal_normalization:
              type: [number, "null"]
            size_multiple:
              type: integer
        working_resolution:
          description: images are resized so that their longest side has this length, or
            (models trained at one size, such as the FastDepth baseline) to exactly width x height
          type: object
          additionalProperties: false
          properties:
            longest_side:
              type: integer
            width:
              type: integer
            height:
              type: integer
        limits:
          type: object
          additionalProperties: false
          required: [max_body_bytes, max_pixels, max_side, queue_depth, max_batch,
            batch_wait_ms, deadline_ms]
          properties:
            max_body_bytes:
              type: integer
            max_pixels:
              type: integer
            max_side:
              type: integer
            queue_depth:
              type: integer
            max_batch:
              type: integer
            batch_wait_ms:
              type: integer
            deadline_ms:
              type: integer
        outputs:
          type: array
          items:
            type: object
            additionalProperties: false
            required: [name, unit, png_scale]
            properties:
              name:
                $ref: "#/components/schemas/OutputName"
              unit:
                type: string
              png_scale:
                type: number
        formats:
          type: array
          items:
            $ref: "#/components/schemas/Format"
        devices:
          type: array
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [name, type]
            properties:
              name:
                type: string
              type:
                type: string
    Health:
      type: object
      additionalProperties: false
      required: [status]
      properties:
        status:
          type: string
          enum: [live, ready]
    Problem:
      type: object
      description: |
        RFC 9457. type is urn:camdepth:problem:<slug>, one of malformed-request,
        undecodable-image, unauthorized, not-acceptable, too-large, unsupported-media-type,
        invalid-intrinsics, invalid-input, queue-full, unavailable, deadline-exceeded,
        not-found, method-not-allowed, uri-too-long, request-timeout, header-too-large,
        too-many-connections, uploads-full, rate-limited, device-error, internal.
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          format: uri
          pattern: "^urn:camdepth:problem:[a-z-]+$"
        title:
          type: string
        status:
          type: integer
          minimum: 400
          maximum: 599
        detail:
          type: string
        instance:
          type: string
          pattern: "^urn:camdepth:request:"
