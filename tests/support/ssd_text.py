"""SSD text written by hand, piece by piece (the system, its elements, components,
connectors and connections), for the tests that give the strict SSP reader archives of
their own."""
NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"')


def ssd(body, version="2.0", after="", system="top", attrs=""):
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription {NS} '
            f'version="{version}" name="test"><ssd:System name="{system}"{attrs}>{body}'
            f'</ssd:System>{after}</ssd:SystemStructureDescription>')


def connector(name, kind, type_="Real", unit=None):
    unit = f' unit="{unit}"' if unit else ""
    return f'<ssd:Connector name="{name}" kind="{kind}"><ssc:{type_}{unit}/></ssd:Connector>'


def component(name, *connectors, inner="", attrs=""):
    return (f'<ssd:Component name="{name}" source="resources/{name}.fmu"{attrs}>'
            f'<ssd:Connectors>{"".join(connectors)}</ssd:Connectors>{inner}</ssd:Component>'
            if connectors else
            f'<ssd:Component name="{name}" source="resources/{name}.fmu"{attrs}>{inner}'
            '</ssd:Component>')


def connection(a, x, b, y, inner="", attrs=""):
    start = f' startElement="{a}"' if a else ""
    end = f' endElement="{b}"' if b else ""
    return (f'<ssd:Connection{start} startConnector="{x}"{end} endConnector="{y}"{attrs}>'
            f'{inner}</ssd:Connection>')


def elements(*items):
    return f"<ssd:Elements>{''.join(items)}</ssd:Elements>"


def connections(*items):
    return f"<ssd:Connections>{''.join(items)}</ssd:Connections>"
