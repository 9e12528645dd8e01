"""HTML pages people look at: the diff page, the golden summary, the compare page.

`page` holds what the three share (the page shell and CSS, data URIs, zoomed crops around the
worst pixels, the A/B flip script); `diff_page`, `golden_summary` and `compare_page` each turn one
kind of result into a page. Plain HTML and CSS with a few lines of script; nothing is fetched.
"""
