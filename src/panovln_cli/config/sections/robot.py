"""``robot``: policy server, Go2 client, camera and the simulated robot (§4.3, DESIGN §5).

The PD constants follow the peers' Go2 deployments (StreamVLN): each 0.25 m / 15° action is
executed closed-loop on odometry, ``Move`` is resent at >= 10 Hz (one ``Move`` lasts ~1 s).
"""

from __future__ import annotations

from pydantic import Field

from ._base import Section

# Go2 closed-loop execution (DESIGN §5)
PD_KP = 3.0
PD_KD = 0.5
MAX_VX_MPS = 1.0
MAX_VYAW_RADPS = 1.2
POSITION_TOLERANCE_M = 0.1
YAW_TOLERANCE_RAD = 0.1
MIN_CONTROL_HZ = 10.0  # Move is fire-and-forget and lasts ~1 s
WATCHDOG_REACTION_S = 0.5  # stale odometry / exceeded step time / exception -> StopMove within this
# robot server
SERVER_HISTORY_FRAMES = 100  # latest frames kept per session (the history rule samples from them)
MAX_PIXELS = 4096 * 2048  # per image: a 4096x2048 panorama (the policy uses 960x480, the camera 1920x960)
MAX_FRAMES_PER_CALL = 32  # 'frames' parts per /v1/plan call: E - 1 <= H - 1 = 17 with the paper's horizon
DEFAULT_PORT = 8765
# camera (Insta360 X-series UVC mode)
CAMERA_SIZE = (1920, 960)
CAMERA_HEIGHT_M = 1.5  # §4.3: mounted 1.5 m above ground


class RobotConfig(Section):
    # server
    host: str = Field("127.0.0.1", description="bind address; loopback unless you mean to expose it")
    port: int = Field(DEFAULT_PORT, ge=0, le=65535)
    token_env: str | None = Field(None, description="env var holding the bearer token")
    max_request_mb: float = Field(8.0, gt=0)
    max_pixels: int = Field(MAX_PIXELS, ge=1, description="decoded pixels per image (W x H), checked from the "
                            "JPEG header before decoding; larger images are refused with 413")
    max_frames_per_call: int = Field(MAX_FRAMES_PER_CALL, ge=0, le=1024, description="most 'frames' parts "
                                     "(observations between two calls) in one /v1/plan request; more are refused "
                                     "with 422 (0: refuse any)")
    session_history: int = Field(SERVER_HISTORY_FRAMES, ge=1, description="frames kept per session")
    max_sessions: int = Field(32, ge=1, description="least recently used sessions beyond this are dropped")
    max_batch: int = Field(8, ge=1, le=256, description="most concurrent sessions' requests run as one batched "
                           "policy call (1: one call per request, no batching)")
    batch_wait_ms: float = Field(5.0, ge=0, le=1000, description="how long a batch waits, from its first "
                                 "request's arrival, for more requests before its call starts")
    decode_reduced: bool = Field(True, description="decode each JPEG at the largest 1/2, 1/4 or 1/8 scale that still "
                                 "covers the largest size the policy resizes it to (libjpeg's DCT-domain "
                                 "reduction, about half the decoding work); false: always at full size")
    # client
    server_url: str = "http://127.0.0.1:8765"
    request_timeout_s: float = Field(10.0, gt=0, description="a slower response aborts the trial")
    max_calls: int = Field(200, ge=1)
    trial_timeout_s: float = Field(600.0, gt=0)
    jpeg_quality: int = Field(90, ge=1, le=100)
    send_width: int | None = Field(960, ge=16, description="client shrinks wider ERPs to this width (x W/2) "
                                   "before sending; the policy's current ERP is 960x480 (Appendix A), raised to an RGB "
                                   "geometry encoder's input width (PanoVGGT 1036) when one is on; None: as is")
    asynchronous: bool = False
    async_min_tail: int = Field(1, ge=1, description="--async: request while at least this many actions remain")
    setting: str | None = None
    # camera (Insta360 X-series)
    camera: str = Field("0", description="device index, video file or RTSP/HTTP URL")
    camera_width: int = CAMERA_SIZE[0]
    camera_height: int = CAMERA_SIZE[1]
    camera_frame_timeout_s: float = Field(2.0, gt=0, description="no fresh frame within this -> error")
    # Go2 driver (StreamVLN-like PD on odometry)
    network_interface: str = "eth0"
    dds_domain: int = 0
    sdk_timeout_s: float = Field(10.0, gt=0, description="SportClient.SetTimeout")
    stop_timeout_s: float = Field(0.2, gt=0, le=WATCHDOG_REACTION_S / 2,
                                  description="reply wait of StopMove / Damp on the fault-stop path (a second "
                                  "SportClient), so both go out within the 0.5 s promise even when the sport "
                                  "service does not answer")
    kp: float = PD_KP
    kd: float = PD_KD
    max_vx: float = Field(MAX_VX_MPS, gt=0)
    max_vyaw: float = Field(MAX_VYAW_RADPS, gt=0)
    position_tolerance_m: float = Field(POSITION_TOLERANCE_M, gt=0)
    yaw_tolerance_rad: float = Field(YAW_TOLERANCE_RAD, gt=0)
    control_hz: float = Field(20.0, ge=MIN_CONTROL_HZ)
    odom_stale_s: float = Field(0.3, gt=0)
    step_timeout_s: float = Field(5.0, gt=0)
    # simulated robot
    sim_forward_speed: float = Field(0.5, gt=0, description="m/s")
    sim_turn_rate: float = Field(1.0, gt=0, description="rad/s")
    sim_network_delay_s: float = Field(0.0, ge=0, description="added to every request (each way: half)")
