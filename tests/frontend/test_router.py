"""The hash router (frontend/js/router.js) in a real browser."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.browser

ROUTE_ONCE_JS = """async () => {
  const { onChange } = await import('/js/router.js');
  const seen = [];
  const settle = () => new Promise((resolve) => setTimeout(resolve, 300));
  // the hash changes, and the handler is installed before the browser dispatches that
  // hashchange: what the app does when its start-up requests end while a user (or a test)
  // navigates. The route is shown once, not once by onChange and again by the event.
  location.hash = '#/runs';
  onChange((route) => seen.push(route && route.name));
  await settle();
  const first = [...seen];
  location.hash = '#/new';  // a later navigation is still followed
  await settle();
  return { first, all: seen };
}"""


def test_a_route_that_changed_while_the_router_started_is_shown_once(page):
    # the run view read its run twice (one view made and destroyed at once) when the app's
    # start-up ended between a navigation and its hashchange event
    page.goto("/#/new")
    page.locator("h1").first.wait_for()
    got = page.evaluate(ROUTE_ONCE_JS)
    assert got["first"] == ["runs"], got
    assert got["all"] == ["runs", "new"], got
