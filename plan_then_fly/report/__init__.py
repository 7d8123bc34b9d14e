"""One scenario's report: tables (CSV), plots (PNG) and the HTML page."""
