"""Data reduction of flown bags: the analyst's report of ``tifs reduce`` (data, tables, figures, findings, HTML)
and the quick-look strip chart (report Sections V, VI and VIII)."""
