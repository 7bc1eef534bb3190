"""The study report's page: rendered from studies/templates/report.html.j2, values escaped."""

import fnmatch
import os
import tomllib
from html.parser import HTMLParser

import pytest

import study_doubles
from studies import runner
from studies.report import DIMENSION_LABEL, analysed, trends, write_report

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TABLE = """description  scene   restitution  seed  friction
e2           'tube'  0.2          1     0.4
e2_s2        =       =            2     =
e5           =       0.5          1     =
e5_s2        =       =            2     =
e8           =       0.8          1     =
e8_s2        =       =            2     =
bad          =       0.5          3     %r
""" % study_doubles.FAIL_FRICTION
# markup characters where the page shows text from the table and the runs
DESCRIPTION = "e2<b>&amp;"
MESSAGE = "a <i>message</i> & 'quotes' \"too\""
TITLE = "s&<t>.table"


class Page(HTMLParser):
    """The page as a reader sees it: its tables (rows of cell texts), images (attributes) and
    the texts of its headings, captions and list items, every character reference resolved."""

    TEXTS = ("td", "th", "h1", "h3", "figcaption", "li")

    def __init__(self, text):
        super().__init__(convert_charrefs=True)
        self.tables, self.images, self.texts, self._open = [], [], {}, None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag == "img":
            self.images.append(dict(attrs))
        if tag in self.TEXTS:
            self._open, self._text = tag, ""

    def handle_data(self, data):
        if self._open:
            self._text += data

    def handle_endtag(self, tag):
        if tag == self._open:
            self.texts.setdefault(tag, []).append(self._text)
            if tag in ("td", "th"):
                self.tables[-1][-1].append(self._text)
            self._open = None


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """(study directory, records, page text) of a small study's report, with markup characters
    in its texts."""
    tmp = tmp_path_factory.mktemp("study")
    (tmp / "s.table").write_text(TABLE)
    out = tmp / "out"
    records = runner.run_study(str(tmp / "s.table"), str(out), simulate=study_doubles.simulate,
                               analyze=study_doubles.analyze, log=lambda line: None,
                               report=False)
    records[0]["description"] = DESCRIPTION
    records[1]["message"] = MESSAGE
    with open(write_report(str(out), records, title=TITLE)) as f:
        return str(out), records, f.read()


def test_report_shows_the_title_and_the_markup_in_texts_as_text(report):
    _, _, text = report
    page = Page(text)
    assert page.texts["h1"] == ["Fouling deposit study: " + TITLE]
    assert "<title>s&amp;&lt;t&gt;.table</title>" in text
    assert [r[0] for r in page.tables[-1][1:]] == [DESCRIPTION, "e2_s2", "e5", "e5_s2", "e8",
                                                   "e8_s2", "bad"]
    assert page.texts["h3"] == ["Row %s (tube)" % DESCRIPTION]
    assert page.texts["li"] == ["e2_s2: " + MESSAGE,
                                "bad: YADE exited with code 1 (stand-in failure)"]
    # the description's and the message's markup is nowhere on the page as markup
    assert DESCRIPTION not in text and "<i>message" not in text


def test_report_verdict_table_quotes_the_trend_fits(report):
    _, records, text = report
    table = Page(text).tables[0]
    assert table[0] == ["rows", "dimension", "slope d(D)/d(porosity)", "95% interval", "n",
                        "claimed sign", "verdict"]
    expected = [["tube", DIMENSION_LABEL[f["dimension"]], "%.4g" % f["fit"]["slope"],
                 "[%.4g, %.4g]" % tuple(f["fit"]["ci95"]), "6",
                 "negative" if f["dimension"] == "fd_pore_contour" else "positive", f["verdict"]]
                for f in trends(analysed(records))]
    assert table[1:] == expected
    # the stand-ins make D_pore fall and D_surface rise with porosity, as the claim says
    assert [row[-1] for row in table[1:]] == ["confirmed", "confirmed"]
    assert text.count('<td class="confirmed">confirmed</td>') == 2


def test_report_figures_exist_and_are_captioned(report):
    out, _, text = report
    page = Page(text)
    # restitution is the one factor swept: no diameter figure
    names = [os.path.basename(image["src"]) for image in page.images]
    assert names == ["dimensions_vs_porosity.png", "porosity_vs_factors.png",
                     "deposit_3d_%s.png" % DESCRIPTION, "%s__section.png" % DESCRIPTION,
                     "boxcount_fits.png"]
    assert sorted(names) == sorted(os.listdir(os.path.join(out, "figures")))
    for image in page.images:
        with open(os.path.join(out, image["src"]), "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert [image["alt"] for image in page.images] == page.texts["figcaption"]
    assert "Section (from the row's analysis)." in page.texts["figcaption"]


def test_report_template_is_package_data():
    """Every template under studies/templates is in the package data an install ships."""
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        globs = tomllib.load(f)["tool"]["setuptools"].get("package-data", {}).get("studies", [])
    names = os.listdir(os.path.join(ROOT, "studies", "templates"))
    assert "report.html.j2" in names
    for name in names:
        assert any(fnmatch.fnmatch("templates/" + name, glob) for glob in globs), name
