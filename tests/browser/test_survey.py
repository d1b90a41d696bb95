"""The surveys' watch on a page's requests (survey.Requests), on a page of events alone."""

from __future__ import annotations

from survey import Requests, Survey


class Request:
    def __init__(self, url, failure=None):
        self.url, self.failure = url, failure


class Page:
    """A page that only hands its events to the handlers registered for them."""

    def __init__(self):
        self.handlers = {}

    def on(self, event, handler):
        self.handlers[event] = handler

    def emit(self, event, request):
        self.handlers[event](request)


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def waited(requests, clock, **kwargs):
    start = clock.now
    for pause in requests.pauses(**kwargs):
        clock.now += pause
    return clock.now - start


def test_a_page_is_quiet_once_no_request_has_been_under_way_for_the_quiet_time():
    page, log, clock = Page(), Survey(), Clock()
    requests = Requests(page, log, clock)
    done = Request("http://127.0.0.1/a.js")
    page.emit("request", done)
    clock.now = 0.3
    page.emit("requestfinished", done)
    assert Requests.QUIET <= waited(requests, clock) < Requests.QUIET + 0.1
    clock.now += 5  # quiet for long already: no wait
    assert waited(requests, clock) == 0
    assert log.failed == []


def test_a_request_that_never_ends_is_named_and_the_wait_ends():
    page, log, clock = Page(), Survey(), Clock()
    requests = Requests(page, log, clock)
    stuck = Request("http://127.0.0.1/stuck.js")
    refused = Request("https://cdn.example/x.js", failure="aborted")
    page.emit("request", stuck)
    page.emit("request", refused)
    page.emit("requestfailed", refused)
    assert 2 <= waited(requests, clock, timeout=2) < 2.1
    assert log.failed == ["https://cdn.example/x.js (aborted)",
                          "http://127.0.0.1/stuck.js (still loading after 2 s)"]
