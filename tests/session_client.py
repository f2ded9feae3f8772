"""A browser session of the served app without a browser: Streamlit's websocket protocol, spoken directly.

What a class's server has to do for a student is run the page scripts and send their elements;
drawing them happens in the student's own browser. This client makes the server do exactly that
work (it opens pages, presses buttons, moves widgets by their keys, reads the elements sent back
and sends the hashes of the large ones it already has, as a browser does) without needing a
browser per student on the server's machine. tests/test_class_server.py and
benchmarks/bench_class.py drive the app with it.

``asyncio`` and the ``websockets`` package (a Streamlit dependency); the messages are Streamlit's
own protobufs (``streamlit.proto``). A widget is found by the key the page gives it: its element
id ends in ``-KEY``.
"""

from __future__ import annotations

import asyncio
import re
import time
from dataclasses import dataclass, field

from streamlit.proto.BackMsg_pb2 import BackMsg
from streamlit.proto.ForwardMsg_pb2 import ForwardMsg

#: ForwardMsg.script_finished values (streamlit.proto.ForwardMsg_pb2.ForwardMsg.ScriptFinishedStatus).
FINISHED_SUCCESSFULLY, FINISHED_WITH_COMPILE_ERROR, FINISHED_EARLY_FOR_RERUN, FINISHED_FRAGMENT_RUN = 0, 1, 2, 3


@dataclass
class Run:
    """What one script run sent: its elements' texts, the widgets it drew (key -> element), how it ended."""

    texts: list[str] = field(default_factory=list)
    widgets: dict[str, tuple[str, object, str]] = field(default_factory=dict)  # key -> (type, proto, fragment id)
    status: int | None = None
    seconds: float = 0.0
    exception: str | None = None


def _texts(element) -> list[str]:
    """The human-readable strings of an element proto (markdown, metric label and value, progress text, ...)."""
    kind = element.WhichOneof("type")
    proto = getattr(element, kind)
    out = []
    for name in ("body", "text", "label", "value", "title", "message"):
        value = getattr(proto, name, None)
        if isinstance(value, str) and value:
            out.append(value)
    return out


class Session:
    """One student's tab: ``await Session.open(url, query)`` then :meth:`page`, :meth:`click`, :meth:`set`."""

    def __init__(self, ws, query: str):
        self.ws, self.query = ws, query
        self.pages: dict[str, str] = {}  # url path -> page script hash
        self.page_hash = ""
        self.widgets: dict[str, tuple[str, object]] = {}  # key -> (type, proto) of the last run
        self.values: dict[str, object] = {}  # widget id -> value set by this client (sent with every rerun)
        self.cached: set[str] = set()  # hashes of the cacheable messages received (a browser's message cache)
        self.runs = 0

    @classmethod
    async def open(cls, url: str, query: str = "", timeout_s: float = 120):
        import websockets

        ws = await websockets.connect(url.replace("http", "ws", 1) + "/_stcore/stream", subprotocols=["streamlit"],
                                      max_size=None, open_timeout=timeout_s)
        return cls(ws, query)

    async def close(self) -> None:
        await self.ws.close()

    async def _rerun(self, triggers: dict[str, object] | None = None, page: str | None = None,
                     timeout_s: float = 300, until=None, fragment: str = "") -> Run:
        msg = BackMsg()
        state = msg.rerun_script
        state.query_string = self.query
        state.fragment_id = fragment  # a widget inside a fragment reruns only the fragment, as in a browser
        state.page_script_hash = self.pages.get(page, "") if page is not None else self.page_hash
        if page is not None and not state.page_script_hash:
            state.page_name = page
        state.cached_message_hashes.extend(sorted(self.cached))
        for widget_id, value in {**self.values, **(triggers or {})}.items():
            w = state.widget_states.widgets.add()
            w.id = widget_id
            if value is True and widget_id in (triggers or {}):
                w.trigger_value = True
            elif isinstance(value, bool):
                w.bool_value = value
            elif isinstance(value, int):
                w.int_value = value
            elif isinstance(value, float):
                w.double_value = value
            elif isinstance(value, list):
                w.double_array_value.data.extend(value)
            else:
                w.string_value = str(value)
        start = time.perf_counter()
        await self.ws.send(msg.SerializeToString())
        return await self._collect(start, timeout_s, until)

    async def _collect(self, start: float, timeout_s: float, until=None) -> Run:
        """Read messages until a run ends (one that reruns at once is followed into the next)."""
        run = Run()
        deadline = start + timeout_s
        while True:
            data = await asyncio.wait_for(self.ws.recv(), timeout=max(0.1, deadline - time.perf_counter()))
            fwd = ForwardMsg()
            fwd.ParseFromString(data)
            kind = fwd.WhichOneof("type")
            if fwd.metadata.cacheable and fwd.hash:
                self.cached.add(fwd.hash)
            if kind == "new_session":
                self.page_hash = fwd.new_session.page_script_hash
            elif kind == "navigation":
                for page in fwd.navigation.app_pages:
                    self.pages[page.url_pathname] = page.page_script_hash
                self.page_hash = fwd.navigation.page_script_hash or self.page_hash
            elif kind == "delta" and fwd.delta.WhichOneof("type") == "new_element":
                element = fwd.delta.new_element
                etype = element.WhichOneof("type")
                proto = getattr(element, etype)
                run.texts.extend(_texts(element))
                widget_id = getattr(proto, "id", "")
                if isinstance(widget_id, str) and widget_id.startswith("$$ID-"):
                    key = widget_id.rsplit("-", 1)[-1] if widget_id.count("-") >= 2 else widget_id
                    run.widgets[key] = (etype, proto, fwd.delta.fragment_id)
                if etype == "exception":
                    run.exception = proto.message
                if until is not None and until(run):
                    run.seconds = time.perf_counter() - start
                    return run
            elif kind == "script_finished":
                status = fwd.script_finished
                if status in (FINISHED_SUCCESSFULLY, FINISHED_WITH_COMPILE_ERROR, FINISHED_FRAGMENT_RUN):
                    run.status, run.seconds = status, time.perf_counter() - start
                    if status == FINISHED_FRAGMENT_RUN:
                        self.widgets.update(run.widgets)  # the fragment's widgets; the others stay
                    else:
                        self.widgets = run.widgets or self.widgets
                    self.runs += 1
                    return run
                # FINISHED_EARLY_FOR_RERUN: the page asked for another run (st.rerun); keep reading

    def widget_id(self, key: str) -> str:
        try:
            return self.widgets[key][1].id
        except KeyError:
            raise KeyError(f"no widget {key!r} on this page (it has {sorted(self.widgets)})") from None

    async def page(self, path: str = "", **options) -> Run:
        """Open the page at ``path`` ("" is the default page): its run, from sending to its end."""
        if not self.pages:  # the first message: the server answers with its pages (navigation)
            return await self._rerun(page=path or None, **options)
        return await self._rerun(page=path, **options)

    async def click(self, key: str, **options) -> Run:
        return await self._rerun(triggers={self.widget_id(key): True}, fragment=self.widgets[key][2], **options)

    async def set(self, key: str, value, **options) -> Run:
        self.values[self.widget_id(key)] = value
        return await self._rerun(fragment=self.widgets[key][2], **options)


def has_text(pattern: str):
    """An ``until`` test: some element's text matches ``pattern`` (a regular expression)."""
    regex = re.compile(pattern)
    return lambda run: any(regex.search(t) for t in run.texts)
