"""A node of this process with its own rclpy context, spun by an executor in a daemon thread.

Used by vistamp-demo (its graph node) and by the multi-process tests (the test's peer node).
"""

from __future__ import annotations

import threading

from vistamp_ros.ros.dds import stay_on_machine


class BackgroundNode:
    """`self.node` in its own context on `domain_id`, spun in a background thread once `setup()` has run.

    Subclasses create their clients and subscriptions in `setup()` (called before the executor starts); more can be
    added afterwards. `num_threads`: a MultiThreadedExecutor with that many threads, None for a single-threaded one.
    `signal_handler_options`: passed to rclpy.init (None: rclpy's default).
    """

    def __init__(self, domain_id: int, name: str, *, num_threads: int | None = None, thread_name: str | None = None,
                 signal_handler_options=None):
        import rclpy
        from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

        self.context = rclpy.Context()
        init_kw = {} if signal_handler_options is None else {"signal_handler_options": signal_handler_options}
        stay_on_machine()  # loopback-only sockets when discovery is LOCALHOST (ros/dds.py)
        rclpy.init(context=self.context, domain_id=domain_id, **init_kw)
        self.node = rclpy.create_node(name, context=self.context)
        self.setup()
        if num_threads is None:
            self.executor = SingleThreadedExecutor(context=self.context)
        else:
            self.executor = MultiThreadedExecutor(num_threads=num_threads, context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name=thread_name, daemon=True)
        self._thread.start()

    def setup(self) -> None:
        """Create what must exist before spinning starts (nothing here)."""

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - shutdown races
            pass

    def close(self):
        try:
            self.executor.shutdown(timeout_sec=2.0)
            self.node.destroy_node()
        finally:
            self.context.try_shutdown()
            self._thread.join(timeout=5.0)
