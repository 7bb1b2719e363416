"""Target languages: one folder each with its printer and Jinja2 templates (see README.md)."""
