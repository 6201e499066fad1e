"""Report sections: each a plain function ``(case, quick) -> Section`` of one reference analysis.

Every number placed in the reproduction table is computed by the section, in this run.
The order of the page is :data:`granucol.report.SECTIONS`.
"""
