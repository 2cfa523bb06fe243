"""A client of the running VSS graph: lifecycle transitions, services, diagnostics and topic listening.

The rig (:mod:`tifs_vss.rig.bringup`) and the integration tests drive the nodes through this one class, with the
standard lifecycle services (``/<node>/change_state``, ``/<node>/get_state``). It owns an rclpy context and
spins it in a background thread, so the caller's thread can block on a transition or wait for a condition.

rclpy and the ROS message packages are imported when a client is made or calls a service (0.4 s): the
modules that hold a client import without them.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

# lifecycle transition name -> (transition id, state it leads to)
TRANSITIONS = {
    "configure": (1, "inactive"),
    "cleanup": (2, "unconfigured"),
    "activate": (3, "active"),
    "deactivate": (4, "inactive"),
    "unconfigured_shutdown": (5, "finalized"),
    "inactive_shutdown": (6, "finalized"),
    "active_shutdown": (7, "finalized"),
}


class GraphClient:
    """An rclpy node of our own in a background executor thread.

    :param name: node name of the client (e.g. ``"tifs_rig"``).
    """

    def __init__(self, name: str = "tifs_rig"):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._lock = threading.Lock()
        self.diagnostics: dict[str, Any] = {}  # node name -> latest DiagnosticStatus
        self._clients: dict[tuple[str, str], Any] = {}
        self._subs: list = []
        self._stop = threading.Event()
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 50)
        self._thread = threading.Thread(target=self._spin, name=f"{name}-spin", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # context shut down under us: stop quietly
                if self._stop.is_set() or not self.context.ok():
                    return
                raise

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self._thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> GraphClient:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- diagnostics ------------------------------------------------------------------------------------
    def _on_diagnostics(self, msg: Any) -> None:
        with self._lock:
            for st in msg.status:
                self.diagnostics[st.name.split("/")[-1]] = st

    def diagnostic(self, node_name: str) -> dict[str, str] | None:
        """The latest /diagnostics values of a node as a dict, plus ``level`` and ``message``."""
        with self._lock:
            st = self.diagnostics.get(node_name)
        if st is None:
            return None
        out = {kv.key: kv.value for kv in st.values}
        out["level"] = int.from_bytes(st.level, "little") if isinstance(st.level, bytes) else int(st.level)
        out["message"] = st.message
        return out

    # -- services ----------------------------------------------------------------------------------------
    def client(self, srv_type: Any, name: str) -> Any:
        key = (srv_type.__name__, name)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, name)
        return self._clients[key]

    def call(self, srv_type: Any, name: str, request: Any, timeout: float = 10.0) -> Any | None:
        """Call a service and wait for the answer; None on timeout or when the server never appeared."""
        cli = self.client(srv_type, name)
        end = time.monotonic() + timeout
        while not cli.service_is_ready():
            if time.monotonic() > end:
                return None
            time.sleep(0.02)
        done = threading.Event()
        future = cli.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(max(0.0, end - time.monotonic())):
            future.cancel()
            return None
        return future.result()

    def change_state(self, node_name: str, transition: str, timeout: float = 10.0) -> bool:
        """Run one lifecycle transition of a node (``configure``, ``activate``, ...); True on success."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        tid, _ = TRANSITIONS[transition]
        req = ChangeState.Request(transition=Transition(id=tid))
        resp = self.call(ChangeState, f"/{node_name}/change_state", req, timeout)
        return bool(resp is not None and resp.success)

    def get_state(self, node_name: str, timeout: float = 5.0) -> str | None:
        """The lifecycle state label of a node (``unconfigured``, ``inactive``, ``active``...), None if silent."""
        from lifecycle_msgs.srv import GetState

        resp = self.call(GetState, f"/{node_name}/get_state", GetState.Request(), timeout)
        return None if resp is None else resp.current_state.label

    def shutdown_node(self, node_name: str, timeout: float = 5.0) -> bool:
        state = self.get_state(node_name, timeout)
        if state in (None, "finalized"):
            return state == "finalized"
        return self.change_state(node_name, f"{state}_shutdown", timeout)

    # -- topics ------------------------------------------------------------------------------------------
    def subscribe(self, topic: str, msg_type: Any, callback: Callable[[Any], None], qos: Any = 100) -> Any:
        sub = self.node.create_subscription(msg_type, topic, callback, qos)
        self._subs.append(sub)
        return sub

    def publisher(self, topic: str, msg_type: Any, qos: Any = 100) -> Any:
        return self.node.create_publisher(msg_type, topic, qos)

    def count_publishers(self, topic: str) -> int:
        return self.node.count_publishers(topic)

    def count_subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)

    def node_names(self) -> list[str]:
        return [n for n, _ns in self.node.get_node_names_and_namespaces()]

    def set_parameter(self, node_name: str, name: str, value: Any, timeout: float = 5.0) -> tuple[bool, str]:
        """Set one parameter of a node through its standard parameter service."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        resp = self.call(SetParameters, f"/{node_name}/set_parameters", req, timeout)
        if resp is None:
            return False, "no answer"
        r = resp.results[0]
        return bool(r.successful), r.reason


def wait_for(predicate: Callable[[], Any], timeout: float, period: float = 0.02) -> Any:
    """Poll ``predicate`` until it returns a truthy value or ``timeout`` seconds pass; return its last value."""
    end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > end:
            return value
        time.sleep(period)
