-- SM-SENS, the sensing service model of isac-uav (docs/sm-sens.md), for
-- Wireshark / tshark: decodes the SM-SENS APER payloads that E2AP carries
-- (RAN function definition, event trigger, action definition, indication
-- header and message, and the SM-SENS encodings our node puts in E2 Setup's
-- component configuration) into a subtree "SM-SENS".
--
--   tshark -X lua_script:tools/wireshark/sm_sens.lua -r e2.pcap -V
--   tshark -X lua_script:tools/wireshark/sm_sens.lua -r e2.pcap -Y sm_sens.det
--
-- Why a postdissector: no Wireshark release has a dissector table (or a
-- preference) that maps a RAN function id / OID to a service-model
-- dissector. Its E2AP dissector decodes every payload as E2SM-KPM (4.0) or
-- picks the service model from a table compiled into it, matched on the
-- RAN function short name and extended only by C code (later releases), so
-- a plugin cannot join it (docs/outputs.md). This script runs
-- after E2AP and takes the byte range of each E2AP PDU in the frame (the
-- `e2ap` protocol item). 4.0 (E2AP v1) does give the octets of
-- ricEventTriggerDefinition, ricActionDefinition, RICindicationHeader and
-- RICindicationMessage as fields, but not our v2 E2 Setup's RAN function
-- list (no ranFunctionID, OID or definition), and which id is SM-SENS is
-- learnt there. So the script walks each PDU's IEs itself, one path for
-- every message and every release: it decodes the payloads of the RAN
-- functions that an earlier E2 Setup Request (or RIC Service Update) of the
-- same association named SM-SENS (by OID, or by the short name of a
-- definition that decodes). Preference "assume_id" covers a capture that
-- starts after E2 Setup.
--
-- The bits follow our encoder, crates/isac-e2/src/smsens.rs. Extension
-- additions are read from the extension bit: the known ones (nms,
-- rangeRateInterval, resolution, hover, crc32) are decoded, later ones are skipped by their length
-- and shown as such. A payload that does not decode keeps what was decoded
-- up to the fault and gets an expert info saying where (never an exception).
--
-- Written for the Lua 5.2 of Wireshark 4.0 and later Luas: no bit32 needed
-- for the bit reader; the CRC uses bit32 where present, native operators
-- otherwise.

local SM_SENS_OID = "2.25.324070324850244979757781816842768680485"
local SM_SENS_NAME = "SM-SENS"

local p = Proto("sm_sens", "SM-SENS")

---------------------------------------------------------------------------
-- Fields
---------------------------------------------------------------------------

local f = {}
local function none(abbr, name) return ProtoField.none(abbr, name) end
local function dbl(abbr, name) return ProtoField.double(abbr, name) end
local function u8(abbr, name, vs) return ProtoField.uint8(abbr, name, base.DEC, vs) end
local function u16(abbr, name) return ProtoField.uint16(abbr, name, base.DEC) end
local function u32(abbr, name) return ProtoField.uint32(abbr, name, base.DEC) end
local function u64(abbr, name) return ProtoField.uint64(abbr, name, base.DEC) end
local function str(abbr, name) return ProtoField.string(abbr, name) end

f.ran_function_id = u16("sm_sens.ran_function_id", "RAN function id")
f.setup_frame = ProtoField.framenum("sm_sens.setup_frame", "Named SM-SENS in frame")

-- E2SM-SENS-RANfunction-Definition
f.def = none("sm_sens.def", "RAN function definition")
f.def_name = none("sm_sens.def.name", "ranFunction-Name")
f.def_short_name = str("sm_sens.def.short_name", "ranFunction-ShortName")
f.def_oid = str("sm_sens.def.oid", "ranFunction-E2SM-OID")
f.def_description = str("sm_sens.def.description", "ranFunction-Description")
f.def_trigger_style = none("sm_sens.def.trigger_style", "ric-EventTriggerStyle")
f.def_report_style = none("sm_sens.def.report_style", "ric-ReportStyle")
f.style_type = u8("sm_sens.def.style.type", "ric-Style-Type")
f.style_name = str("sm_sens.def.style.name", "ric-Style-Name")

-- E2SM-SENS-EventTriggerDefinition
f.trigger = u8("sm_sens.trigger", "Event trigger definition", { [0] = "everyCpi" })

-- E2SM-SENS-ActionDefinition
f.action = none("sm_sens.action", "Action definition")
f.action_style = u8("sm_sens.action.style", "ric-Style-Type")
f.action_max = u16("sm_sens.action.max_detections", "maxDetectionsPerIndication")

-- E2SM-SENS-IndicationHeader
f.hdr = none("sm_sens.hdr", "Indication header")
f.hdr_schema = u32("sm_sens.hdr.schema_version", "schemaVersion")
f.hdr_node = str("sm_sens.hdr.node_id", "nodeId")
f.hdr_sequence = u64("sm_sens.hdr.sequence", "sequence")
f.hdr_cpi = u64("sm_sens.hdr.cpi", "cpiIndex")
f.hdr_sensor_time = dbl("sm_sens.hdr.sensor_time", "sensorTime (s)")
f.hdr_wall_time = dbl("sm_sens.hdr.wall_time", "wallTime (Unix s)")
f.hdr_handoff = u64("sm_sens.hdr.handoff_time", "handoffTime (ns since the Unix epoch)")
f.hdr_first_sequence = u64("sm_sens.hdr.first_sequence", "firstSequence")
f.hdr_part = u16("sm_sens.hdr.part", "part")
f.hdr_parts = u16("sm_sens.hdr.parts", "parts")
f.geometry = none("sm_sens.hdr.geometry", "geometry (BistaticGeometry, ENU m)")
local VEC3 = { "gnb", "ue", "boresight", "columnAxis", "rowAxis" }
local VEC3_ABBR = { "gnb", "ue", "boresight", "column_axis", "row_axis" }
f.pair_id = u8("sm_sens.hdr.geometry.pair_id", "pairId (the report's UE in a scene of several)")
f.vec3 = {}
for i, name in ipairs(VEC3) do
    local a = "sm_sens.hdr.geometry." .. VEC3_ABBR[i]
    f.vec3[i] = {
        none(a, name),
        dbl(a .. ".x", "x"), dbl(a .. ".y", "y"), dbl(a .. ".z", "z"),
    }
end
f.operating = none("sm_sens.hdr.operating", "operating (DetectorOperatingData)")
local OPERATING = {
    { "notch_halfwidth", "notchHalfwidth (m/s)" },
    { "pfa_nominal", "pfaNominal" },
    { "range_resolution", "rangeResolution (m)" },
    { "range_bin", "rangeBin (m)" },
    { "range_rate_resolution", "rangeRateResolution (m/s)" },
    { "range_rate_bin", "rangeRateBin (m/s)" },
    { "range_gate_min", "rangeGateMin (m)" },
    { "range_gate_max", "rangeGateMax (m)" },
    { "sigma_range", "sigmaRange (m)" },
    { "sigma_range_rate", "sigmaRangeRate (m/s)" },
    { "sigma_azimuth", "sigmaAzimuth (deg)" },
    { "sigma_elevation", "sigmaElevation (deg)" },
}
f.op = {}
for i, o in ipairs(OPERATING) do
    f.op[i] = dbl("sm_sens.hdr.operating." .. o[1], o[2])
end
f.op_rows = u32("sm_sens.hdr.operating.array_rows", "arrayRows")
f.op_columns = u32("sm_sens.hdr.operating.array_columns", "arrayColumns")
f.op_spacing = dbl("sm_sens.hdr.operating.array_spacing", "arraySpacing (m)")
f.op_wavelength = dbl("sm_sens.hdr.operating.array_wavelength", "arrayWavelength (m)")
f.nms = none("sm_sens.hdr.operating.nms", "nms (NmsWindow)")
f.nms_range_bins = u32("sm_sens.hdr.operating.nms.range_bins", "rangeBins")
f.nms_doppler_bins = u32("sm_sens.hdr.operating.nms.doppler_bins", "dopplerBins")
f.nms_rule = u8("sm_sens.hdr.operating.nms.rule", "rule",
    { [0] = "localMax", [1] = "greedy", [2] = "lobe" })
f.nms_lobe_margin = dbl("sm_sens.hdr.operating.nms.lobe_margin", "lobeMargin (dB)")
f.range_rate_interval = dbl("sm_sens.hdr.operating.range_rate_interval", "rangeRateInterval (m/s)")

-- E2SM-SENS-IndicationMessage
f.msg = u8("sm_sens.msg", "Indication message", { [0] = "detections", [1] = "endOfStream" })
f.msg_crossers = u64("sm_sens.msg.crossers", "crossers")
f.msg_dropped = u64("sm_sens.msg.dropped", "dropped")
f.msg_count = u16("sm_sens.msg.count", "detections")
f.det = u16("sm_sens.det", "Detection")
f.det_excess_range = dbl("sm_sens.det.excess_range", "excessRange (m)")
f.det_range_rate = dbl("sm_sens.det.range_rate", "rangeRate (m/s)")
f.det_azimuth = dbl("sm_sens.det.azimuth", "azimuth (deg)")
f.det_elevation = dbl("sm_sens.det.elevation", "elevation (deg)")
f.det_snr = dbl("sm_sens.det.snr", "snr (dB)")
f.det_power = dbl("sm_sens.det.power", "power (dB)")
f.det_range_bin = u32("sm_sens.det.range_bin", "rangeBin")
f.det_doppler_bin = u32("sm_sens.det.doppler_bin", "dopplerBin")
f.res = none("sm_sens.det.resolution", "resolution (CellResolution)")
f.res_sources = u32("sm_sens.det.resolution.sources", "sources")
f.res_residual = dbl("sm_sens.det.resolution.residual", "residual (dB)")
f.det_hover = ProtoField.bool("sm_sens.det.hover", "hover (a body in the notch, found by its rotors)")
f.eos_next = u64("sm_sens.eos.next_sequence", "nextSequence")
f.eos_reports = u64("sm_sens.eos.reports", "reports")
f.eos_lost = u64("sm_sens.eos.lost_cpis", "lostCpis")
f.crc32 = ProtoField.uint32("sm_sens.msg.crc32", "crc32", base.HEX)
f.crc32_computed = ProtoField.uint32("sm_sens.msg.crc32.computed", "crc32 computed", base.HEX)
f.crc32_good = ProtoField.bool("sm_sens.msg.crc32.good", "crc32 matches")

-- E2 Setup's component configuration, where our node puts SM-SENS encodings
f.component = none("sm_sens.component", "E2 node component configuration")

f.unknown = ProtoField.bytes("sm_sens.unknown_extension", "Unknown extension addition")

local list = {}
local function collect(t)
    for _, v in pairs(t) do
        if type(v) == "table" then collect(v) else list[#list + 1] = v end
    end
end
collect(f)
p.fields = list

local e_malformed = ProtoExpert.new("sm_sens.malformed", "SM-SENS payload does not decode",
    expert.group.MALFORMED, expert.severity.ERROR)
local e_unknown = ProtoExpert.new("sm_sens.unknown_extension.expert",
    "Unknown extension addition skipped", expert.group.UNDECODED, expert.severity.NOTE)
local e_crc = ProtoExpert.new("sm_sens.crc32.bad", "crc32 does not match the content",
    expert.group.CHECKSUM, expert.severity.WARN)
local e_e2ap = ProtoExpert.new("sm_sens.e2ap", "E2AP PDU not walked to its SM-SENS payloads",
    expert.group.MALFORMED, expert.severity.WARN)
p.experts = { e_malformed, e_unknown, e_crc, e_e2ap }

p.prefs.assume = Pref.bool("Assume without E2 Setup", false,
    "Decode RAN function 'assume_id' as SM-SENS where no E2 Setup in the capture named it")
p.prefs.assume_id = Pref.uint("assume_id", 1, "RAN function id to assume is SM-SENS")

---------------------------------------------------------------------------
-- An ALIGNED PER bit reader over a TvbRange (X.691; most significant bit first)
---------------------------------------------------------------------------

local R = {}
R.__index = R

local function reader(range)
    return setmetatable({ rg = range, n = range and range:len() or 0, pos = 0 }, R)
end

-- Errors are tables, so the payload decoders can tell a decode fault (an
-- expert info) from a bug in this script (also shown, with its message).
local function fail(r, what, msg)
    error({ sm_sens = true, what = what, bit = r.pos, msg = msg }, 0)
end

function R:bit(what)
    if self.pos >= self.n * 8 then fail(self, what, "truncated") end
    local b = self.rg:range(math.floor(self.pos / 8), 1):uint()
    local sh = 7 - self.pos % 8
    self.pos = self.pos + 1
    return math.floor(b / 2 ^ sh) % 2 == 1
end

function R:bits(k, what)
    local v = 0
    for _ = 1, k do v = v * 2 + (self:bit(what) and 1 or 0) end
    return v
end

function R:align()
    self.pos = math.min(math.ceil(self.pos / 8) * 8, self.n * 8)
end

-- k whole octets at the next octet boundary, as a TvbRange (nil for 0).
function R:octets(k, what)
    self:align()
    local start = self.pos / 8
    if k > self.n - start then
        fail(self, what, string.format("truncated: %d octets wanted, %d left", k, self.n - start))
    end
    self.pos = self.pos + 8 * k
    if k == 0 then return nil end
    return self.rg:range(start, k)
end

-- The octets touched from bit `from` to the current position (for an item).
function R:span(from)
    local a = math.floor(from / 8)
    local b = math.max(math.ceil(self.pos / 8), a + 1)
    if self.n == 0 then return nil end
    if a >= self.n then a = self.n - 1 end
    if b > self.n then b = self.n end
    return self.rg:range(a, b - a)
end

local function bits_for(range)
    local k = 0
    while 2 ^ k < range do k = k + 1 end
    return k
end

-- A constrained whole number lb..ub with a range of at most 64K.
function R:constrained(lb, ub, what)
    local range = ub - lb + 1
    local off
    if range == 1 then
        off = 0
    elseif range <= 255 then
        off = self:bits(bits_for(range), what)
    elseif range == 256 then
        self:align()
        off = self:bits(8, what)
    else
        self:align()
        off = self:bits(16, what)
    end
    if off >= range then
        fail(self, what, string.format("value offset %d outside a range of %d", off, range))
    end
    return lb + off
end

-- INTEGER (0..2^32-1): 2-bit length, then 1 to 4 aligned octets.
function R:u32(what)
    local len = self:bits(2, what) + 1
    local o = self:octets(len, what)
    return o:uint(), o
end

-- INTEGER (0..2^64-1): 3-bit length, then 1 to 8 aligned octets (a UInt64).
function R:u64(what)
    local len = self:bits(3, what) + 1
    local o = self:octets(len, what)
    return o:uint64(), o
end

-- Float64 ::= OCTET STRING (SIZE (8)): IEEE 754 binary64, big-endian.
function R:f64(what)
    local o = self:octets(8, what)
    return o:float(), o
end

-- An unconstrained length determinant: (length, fragmented?).
function R:length(what)
    self:align()
    local first = self:bits(8, what)
    if first < 0x80 then return first, false end
    if first < 0xC0 then return (first - 0x80) * 256 + self:bits(8, what), false end
    local m = first - 0xC0
    if m < 1 or m > 4 then fail(self, what, "fragment multiplier " .. m) end
    return m * 16384, true
end

-- An OCTET STRING without size constraint, or an open type: its octets as
-- a TvbRange (nil when empty). Fragments (16K units) are joined into a new
-- data source named `name`.
function R:open(what, name)
    local len, frag = self:length(what)
    if not frag then return self:octets(len, what), len end
    local ba = ByteArray.new()
    while true do
        local o = self:octets(len, what)
        if o then ba:append(o:bytes()) end
        if not frag then break end
        len, frag = self:length(what)
    end
    if ba:len() == 0 then return nil, 0 end
    return ba:tvb(name or what):range(), ba:len()
end

-- PrintableString (SIZE (lb..ub, ...)), root sizes.
function R:printable(lb, ub, what)
    if self:bit(what) then fail(self, what, "string size outside the root range") end
    local n = self:constrained(lb, ub, what)
    local o = self:octets(n, what)
    return o and o:string() or "", o
end

-- A normally small non-negative whole number.
function R:small(what)
    if not self:bit(what) then return self:bits(6, what) end
    local len = self:length(what)
    local o = self:octets(len, what)
    if not o or len > 4 then fail(self, what, len .. "-octet normally small number") end
    return o:uint()
end

-- The extension additions after a set extension bit: one entry per bit of
-- the presence bitmap, the addition's octets (TvbRange) or false.
function R:additions(what)
    local n = self:small(what) + 1
    if n > self.n * 8 - self.pos then fail(self, what, "truncated extension bitmap") end
    local present = {}
    for i = 1, n do present[i] = self:bit(what) end
    local out = {}
    for i = 1, n do
        if present[i] then
            local o, len = self:open(what)
            out[i] = { range = o, len = len }
        else
            out[i] = false
        end
    end
    return out
end

-- The trailing bits of a service-model octet string are padding only.
function R:done(what)
    if self.n * 8 - self.pos >= 8 then fail(self, what, "trailing octets after the value") end
end

---------------------------------------------------------------------------
-- SM-SENS payloads (docs/sm-sens.md, crates/isac-e2/src/smsens.rs)
---------------------------------------------------------------------------

-- Show the additions from index `first` on as unknown (skipped by length).
local function unknown_additions(tree, adds, first, what)
    for i = first, #adds do
        local a = adds[i]
        if a then
            local it = a.range and tree:add(f.unknown, a.range) or tree
            it:add_proto_expert_info(e_unknown, string.format(
                "%s: unknown extension addition #%d skipped (%d octets)", what, i, a.len))
        end
    end
end

-- After a SEQUENCE's root: its additions, decoded by `known[i](reader, tree)`.
local function extensions(r, tree, ext, what, known)
    if not ext then return end
    local adds = r:additions(what)
    known = known or {}
    for i, dec in ipairs(known) do
        local a = adds[i]
        if a then
            local inner = reader(a.range)
            dec(inner, tree)
            inner:done(what)
        end
    end
    unknown_additions(tree, adds, #known + 1, what)
end

local function add_u32(tree, field, r, what)
    local v, o = r:u32(what)
    return tree:add(field, o, v), v
end
local function add_u64(tree, field, r, what)
    local v, o = r:u64(what)
    return tree:add(field, o, v), v
end
local function add_f64(tree, field, r, what)
    local v, o = r:f64(what)
    return tree:add(field, o, v), v
end
local function add_printable(tree, field, r, lb, ub, what)
    local s0 = r.pos
    local v = r:printable(lb, ub, what)
    return tree:add(field, r:span(s0), v), v
end

local function styles(r, tree, field, what)
    local n = r:constrained(1, 63, what)
    for _ = 1, n do
        local s0 = r.pos
        local st = tree:add(field, r:span(s0))
        local ext = r:bit(what)
        local s1 = r.pos
        local t = r:constrained(0, 255, what)
        st:add(f.style_type, r:span(s1), t)
        local _, name = add_printable(st, f.style_name, r, 1, 150, what)
        extensions(r, st, ext, what)
        st:set_len(r:span(s0):len())
        st:append_text(string.format(": %d %s", t, name))
    end
end

local function dec_definition(range, tree)
    local r = reader(range)
    local t = tree:add(f.def, range)
    local what = "E2SM-SENS-RANfunction-Definition"
    local ext = r:bit(what)
    local nt = t:add(f.def_name, range)
    local next = r:bit("RANfunction-Name")
    local _, short = add_printable(nt, f.def_short_name, r, 1, 150, "ranFunction-ShortName")
    local _, oid = add_printable(nt, f.def_oid, r, 1, 1000, "ranFunction-E2SM-OID")
    add_printable(nt, f.def_description, r, 1, 150, "ranFunction-Description")
    extensions(r, nt, next, "RANfunction-Name")
    styles(r, t, f.def_trigger_style, "ric-EventTriggerStyle-List")
    styles(r, t, f.def_report_style, "ric-ReportStyle-List")
    extensions(r, t, ext, what)
    r:done(what)
    t:append_text(": " .. short)
    return short, oid
end

local function dec_trigger(range, tree)
    local r = reader(range)
    local what = "E2SM-SENS-EventTriggerDefinition"
    if r:bit(what) then
        local k = r:small(what)
        local _, len = r:open(what)
        local it = tree:add(f.unknown, range)
        it:add_proto_expert_info(e_unknown, string.format(
            "%s: unknown extension alternative %d skipped (%d octets)", what, k, len))
        return
    end
    tree:add(f.trigger, range, 0)
    r:done(what)
end

local function dec_action(range, tree)
    local r = reader(range)
    local what = "E2SM-SENS-ActionDefinition"
    local t = tree:add(f.action, range)
    local ext = r:bit(what)
    local has_max = r:bit(what)
    local s0 = r.pos
    local style = r:constrained(0, 255, "ric-Style-Type")
    t:add(f.action_style, r:span(s0), style)
    if has_max then
        s0 = r.pos
        t:add(f.action_max, r:span(s0), r:constrained(1, 4096, "maxDetectionsPerIndication"))
    end
    extensions(r, t, ext, what)
    r:done(what)
end

local function vec3(r, tree, i)
    local fs = f.vec3[i]
    r:align()
    local s0 = r.pos
    local t = tree:add(fs[1], r:span(s0))
    local _, x = add_f64(t, fs[2], r, VEC3[i])
    local _, y = add_f64(t, fs[3], r, VEC3[i])
    local _, z = add_f64(t, fs[4], r, VEC3[i])
    t:set_len(r:span(s0):len())
    t:append_text(string.format(": (%g, %g, %g)", x, y, z))
end

local function dec_nms(r, tree)
    local s0 = r.pos
    local t = tree:add(f.nms, r:span(s0))
    local what = "NmsWindow"
    local ext = r:bit(what)
    add_u32(t, f.nms_range_bins, r, "rangeBins")
    add_u32(t, f.nms_doppler_bins, r, "dopplerBins")
    local s1 = r.pos
    if r:bit("NmsRule") then
        local k = r:small("NmsRule")
        t:add(f.nms_rule, r:span(s1), 3 + k):append_text(" (extension value)")
    else
        t:add(f.nms_rule, r:span(s1), r:constrained(0, 2, "NmsRule"))
    end
    add_f64(t, f.nms_lobe_margin, r, "lobeMargin")
    extensions(r, t, ext, what)
    t:set_len(r:span(s0):len())
end

local function dec_pair_id(r, tree)
    local s0 = r.pos
    local v = r:constrained(1, 64, "pairId")
    tree:add(f.pair_id, r:span(s0), v)
end

local function dec_range_rate_interval(r, tree)
    add_f64(tree, f.range_rate_interval, r, "rangeRateInterval")
end

-- Returns a short summary for the Info column.
local function dec_header(range, tree)
    local r = reader(range)
    local what = "E2SM-SENS-IndicationHeader"
    local t = tree:add(f.hdr, range)
    local ext = r:bit(what)
    local has_wall = r:bit(what)
    add_u32(t, f.hdr_schema, r, "schemaVersion")
    local s0 = r.pos
    local node = r:open("nodeId")
    t:add(f.hdr_node, r:span(s0), node and node:string(ENC_UTF_8) or "")
    local _, seq = add_u64(t, f.hdr_sequence, r, "sequence")
    add_u64(t, f.hdr_cpi, r, "cpiIndex")
    add_f64(t, f.hdr_sensor_time, r, "sensorTime")
    if has_wall then add_f64(t, f.hdr_wall_time, r, "wallTime") end
    add_u64(t, f.hdr_handoff, r, "handoffTime")
    add_u64(t, f.hdr_first_sequence, r, "firstSequence")
    s0 = r.pos
    local part = r:constrained(0, 65534, "part")
    t:add(f.hdr_part, r:span(s0), part)
    s0 = r.pos
    local parts = r:constrained(1, 65535, "parts")
    local pit = t:add(f.hdr_parts, r:span(s0), parts)
    if part >= parts then
        pit:add_proto_expert_info(e_malformed, string.format("part %d of %d", part, parts))
    end
    local g = t:add(f.geometry, range)
    local gext = r:bit("BistaticGeometry")
    for i = 1, #VEC3 do vec3(r, g, i) end
    extensions(r, g, gext, "BistaticGeometry", { dec_pair_id })
    local o = t:add(f.operating, range)
    local oext = r:bit("DetectorOperatingData")
    for i = 1, #OPERATING do add_f64(o, f.op[i], r, "DetectorOperatingData") end
    add_u32(o, f.op_rows, r, "arrayRows")
    add_u32(o, f.op_columns, r, "arrayColumns")
    add_f64(o, f.op_spacing, r, "arraySpacing")
    add_f64(o, f.op_wavelength, r, "arrayWavelength")
    extensions(r, o, oext, "DetectorOperatingData", { dec_nms, dec_range_rate_interval })
    extensions(r, t, ext, what)
    r:done(what)
    local node_s = node and node:string(ENC_UTF_8) or ""
    t:append_text(string.format(": %s seq %s part %d/%d", node_s, tostring(seq), part + 1, parts))
    return string.format("%s seq %s part %d/%d", node_s, tostring(seq), part + 1, parts)
end

local function dec_resolution(r, tree)
    local s0 = r.pos
    local t = tree:add(f.res, r:span(s0))
    local what = "CellResolution"
    local ext = r:bit(what)
    local _, n = add_u32(t, f.res_sources, r, "sources")
    local _, res = add_f64(t, f.res_residual, r, "residual")
    extensions(r, t, ext, what)
    t:set_len(r:span(s0):len())
    t:append_text(string.format(": %d source(s), residual %g dB", n, res))
end

local function dec_hover(r, tree)
    local s0 = r.pos
    local v = r:bit("hover")
    tree:add(f.det_hover, r:span(s0), v)
end

---------------------------------------------------------------------------
-- crc32 (docs/sm-sens.md "Integrity"): CRC-32 (IEEE 802.3 / zlib) of the
-- header octets and the message encoded without the crc32 addition.
---------------------------------------------------------------------------

local bxor, band, rshift
if bit32 then
    bxor, band, rshift = bit32.bxor, bit32.band, bit32.rshift
else
    bxor = load("return function(a, b) return a ~ b end")()
    band = load("return function(a, b) return a & b end")()
    rshift = load("return function(a, n) return a >> n end")()
end

local CRC_TABLE = {}
for i = 0, 255 do
    local c = i
    for _ = 1, 8 do
        if c % 2 == 1 then c = bxor(rshift(c, 1), 0xEDB88320) else c = rshift(c, 1) end
    end
    CRC_TABLE[i] = c
end

local function crc32(chunks)
    local c = 0xFFFFFFFF
    for _, bytes in ipairs(chunks) do
        for i = 1, #bytes do
            c = bxor(rshift(c, 8), CRC_TABLE[band(bxor(c, bytes[i]), 0xFF)])
        end
    end
    return bxor(c, 0xFFFFFFFF)
end

local function octets_of(range)
    local t = {}
    if range then
        local ba = range:bytes()
        for i = 0, ba:len() - 1 do t[#t + 1] = ba:get_index(i) end
    end
    return t
end

-- The message's octets up to bit `stop` (where the extension bitmap of the
-- alternative starts), its extension bit (bit 2) cleared, zero-padded: the
-- canonical encoding of the same value without the crc32 addition.
local function without_crc(range, stop)
    local t = octets_of(range)
    local keep = math.ceil(stop / 8)
    for i = #t, keep + 1, -1 do t[i] = nil end
    if stop % 8 ~= 0 then
        local unused = 8 - stop % 8
        t[keep] = math.floor(t[keep] / 2 ^ unused) * 2 ^ unused
    end
    if math.floor(t[1] / 32) % 2 == 1 then t[1] = t[1] - 32 end
    return t
end

-- The crc32 addition (index 1) and unknown later ones; checks the CRC when
-- it is the only addition present.
local function crc_extensions(r, tree, ext, what, msg_range, header_range)
    if not ext then return end
    local stop = r.pos
    local adds = r:additions(what)
    local a = adds[1]
    if a then
        local inner = reader(a.range)
        local crc, o = inner:u32("crc32")
        inner:done("crc32")
        local it = tree:add(f.crc32, o, crc)
        local others = false
        for i = 2, #adds do if adds[i] then others = true end end
        if header_range and not others then
            local want = crc32({ octets_of(header_range), without_crc(msg_range, stop) })
            tree:add(f.crc32_computed, o, want):set_generated()
            tree:add(f.crc32_good, o, want == crc):set_generated()
            if want == crc then
                it:append_text(" [correct]")
            else
                it:append_text(" [incorrect]")
                it:add_proto_expert_info(e_crc, string.format(
                    "crc32 0x%08x, the header and message give 0x%08x", crc, want))
            end
        end
    end
    unknown_additions(tree, adds, 2, what)
end

local function dec_message(range, tree, header_range)
    local r = reader(range)
    local what = "E2SM-SENS-IndicationMessage"
    if r:bit(what) then
        local k = r:small(what)
        local _, len = r:open(what)
        local it = tree:add(f.unknown, range)
        it:add_proto_expert_info(e_unknown, string.format(
            "%s: unknown extension alternative %d skipped (%d octets)", what, k, len))
        return "unknown alternative"
    end
    local choice = r:constrained(0, 1, what)
    local t = tree:add(f.msg, range, choice)
    local summary
    if choice == 0 then
        local ext = r:bit("DetectionsPart")
        add_u64(t, f.msg_crossers, r, "crossers")
        add_u64(t, f.msg_dropped, r, "dropped")
        local s0 = r.pos
        local n = r:constrained(0, 4096, "detections")
        t:add(f.msg_count, r:span(s0), n)
        -- Each detection is at least 1 + 6 * 64 + 2 * 10 bits.
        if n * 405 > range:len() * 8 - r.pos + 7 then
            fail(r, "detections", n .. " detections cannot fit in what is left")
        end
        for k = 0, n - 1 do
            local d0 = r.pos
            local d = t:add(f.det, r:span(d0), k)
            local dext = r:bit("Detection")
            local _, er = add_f64(d, f.det_excess_range, r, "excessRange")
            local _, rr = add_f64(d, f.det_range_rate, r, "rangeRate")
            add_f64(d, f.det_azimuth, r, "azimuth")
            add_f64(d, f.det_elevation, r, "elevation")
            local _, snr = add_f64(d, f.det_snr, r, "snr")
            add_f64(d, f.det_power, r, "power")
            add_u32(d, f.det_range_bin, r, "rangeBin")
            add_u32(d, f.det_doppler_bin, r, "dopplerBin")
            extensions(r, d, dext, "Detection", { dec_resolution, dec_hover })
            d:set_len(r:span(d0):len())
            d:set_text(string.format("Detection %d: %.2f m, %.3f m/s, %.1f dB", k, er, rr, snr))
        end
        crc_extensions(r, t, ext, "DetectionsPart", range, header_range)
        t:append_text(string.format(", %d detection(s)", n))
        summary = string.format("%d detection(s)", n)
    else
        local ext = r:bit("EndOfStream")
        local _, nxt = add_u64(t, f.eos_next, r, "nextSequence")
        add_u64(t, f.eos_reports, r, "reports")
        add_u64(t, f.eos_lost, r, "lostCpis")
        crc_extensions(r, t, ext, "EndOfStream", range, header_range)
        summary = "end of stream, next sequence " .. tostring(nxt)
    end
    r:done(what)
    return summary
end

-- A tree that takes every call and keeps nothing: decoding to learn a
-- value (is this definition SM-SENS?) without showing it.
local NULL_TREE = setmetatable({}, { __index = function() return function(self) return self end end })

-- Run a payload decoder; a fault becomes an expert info on `tree`.
local function guarded(tree, name, dec, range, ...)
    if not range then
        tree:add_proto_expert_info(e_malformed, name .. ": empty")
        return nil
    end
    local ok, res, res2 = pcall(dec, range, tree, ...)
    if ok then return res, res2 end
    if type(res) == "table" and res.sm_sens then
        tree:add_proto_expert_info(e_malformed, string.format(
            "%s: %s at bit %d: %s", name, res.what, res.bit, res.msg))
    else
        tree:add_proto_expert_info(e_malformed, name .. ": " .. tostring(res))
    end
    return nil
end

---------------------------------------------------------------------------
-- E2AP: the IEs that carry service-model payloads (crates/isac-e2/src/codec)
---------------------------------------------------------------------------

local IE = {
    RAN_FUNCTION_ID = 5, RAN_FUNCTION_ITEM = 8, RAN_FUNCTIONS_ADDED = 10,
    RAN_FUNCTIONS_MODIFIED = 12, RIC_INDICATION_HEADER = 25,
    RIC_INDICATION_MESSAGE = 26, RIC_SUBSCRIPTION_DETAILS = 30,
    E2NODE_COMPONENT_CONFIG_ADDITION = 50,
}
local PROC = { E2_SETUP = 1, RIC_INDICATION = 5, RIC_SERVICE_UPDATE = 7, RIC_SUBSCRIPTION = 8 }

-- A ProtocolIE-Field: (id, value octets).
local function ie_field(r, what)
    local id = r:constrained(0, 65535, what)
    r:bits(2, "criticality")
    local v = r:open(what)
    return id, v
end

-- (choice, procedure code, {id -> value TvbRange}) of one E2AP PDU.
local function e2ap_ies(range)
    local r = reader(range)
    if r:bit("E2AP-PDU") then fail(r, "E2AP-PDU", "extension alternative") end
    local choice = r:constrained(0, 2, "E2AP-PDU")
    local code = r:constrained(0, 255, "procedureCode")
    r:bits(2, "criticality")
    local m = reader(r:open("value", "E2AP value"))
    m:bit("message")
    local ies = {}
    for _ = 1, m:constrained(0, 65535, "protocolIEs") do
        local id, v = ie_field(m, "ProtocolIE-Field")
        if ies[id] == nil then ies[id] = v or false end
    end
    return choice, code, ies
end

-- The octets of an IE whose value is an OCTET STRING (nil if absent or empty).
local function unwrap(v, name)
    if not v then return nil end
    local ok, o = pcall(function() return reader(v):open(name, name) end)
    return ok and o or nil
end

local function ran_function_id(v)
    return reader(v):constrained(0, 4095, "RANfunctionID")
end

-- RANfunctions-List: {id, definition TvbRange, oid (nil if absent)} per item.
local function ran_functions(v)
    local r = reader(v)
    local out = {}
    for _ = 1, r:constrained(1, 256, "RANfunctions-List") do
        local _, item = ie_field(r, "RANfunction-Item")
        local ir = reader(item)
        ir:bit("RANfunction-Item")
        local fn = { id = ir:constrained(0, 4095, "ranFunctionID") }
        fn.definition = ir:open("ranFunctionDefinition", "SM-SENS RAN function definition")
        ir:constrained(0, 4095, "ranFunctionRevision")
        local ok, oid = pcall(function() return ir:printable(1, 1000, "ranFunctionOID") end)
        if ok then fn.oid = oid end
        out[#out + 1] = fn
    end
    return out
end

-- E2nodeComponentConfigAddition-List: {request, response} octets per item.
local function component_configs(v)
    local r = reader(v)
    local out = {}
    for _ = 1, r:constrained(1, 1024, "E2nodeComponentConfigAddition-List") do
        local _, item = ie_field(r, "E2nodeComponentConfigAddition-Item")
        local ir = reader(item)
        ir:bit("E2nodeComponentConfigAddition-Item")
        if ir:bit("E2nodeComponentInterfaceType") then
            ir:small("E2nodeComponentInterfaceType")
        else
            ir:constrained(0, 6, "E2nodeComponentInterfaceType")
        end
        local what = "E2nodeComponentID"
        if ir:bit(what) then fail(ir, what, "extension alternative") end
        local alt = ir:constrained(0, 6, what)
        local iext = ir:bit(what)
        if alt == 0 or alt == 5 then -- ng (amf-name), s1 (mme-name)
            ir:printable(1, 150, what)
        elseif alt >= 2 and alt <= 4 then -- e1, f1, w1: INTEGER (0..2^36-1)
            ir:octets(ir:bits(3, what) + 1, what)
        else
            fail(ir, what, "Xn / X2 component ids are not modelled")
        end
        if iext then ir:additions(what) end
        ir:bit("E2nodeComponentConfiguration")
        out[#out + 1] = {
            request = ir:open("e2nodeComponentRequestPart", "SM-SENS component request part"),
            response = ir:open("e2nodeComponentResponsePart", "SM-SENS component response part"),
        }
    end
    return out
end

-- RICsubscriptionDetails: event trigger octets and the action definitions.
local function subscription_details(v)
    local r = reader(v)
    r:bit("RICsubscriptionDetails")
    local trigger = r:open("ricEventTriggerDefinition", "SM-SENS event trigger")
    local actions = {}
    for _ = 1, r:constrained(1, 16, "RICactions-ToBeSetup-List") do
        local _, item = ie_field(r, "RICaction-ToBeSetup-Item")
        local ar = reader(item)
        ar:bit("RICaction-ToBeSetup-Item")
        local has_def = ar:bit("ricActionDefinition")
        ar:bit("ricSubsequentAction")
        local a = { id = ar:constrained(0, 255, "ricActionID") }
        if ar:bit("RICactionType") then ar:small("RICactionType") else ar:constrained(0, 2, "RICactionType") end
        if has_def then
            a.definition = ar:open("ricActionDefinition", "SM-SENS action definition")
        end
        actions[#actions + 1] = a
    end
    return trigger, actions
end

---------------------------------------------------------------------------
-- Which RAN function ids are SM-SENS: learnt from E2 Setup / Service Update
---------------------------------------------------------------------------

-- conversation -> list of {frame, id, sm_sens}
local mappings = {}

function p.init()
    mappings = {}
end

local function conversation(pinfo)
    local a = tostring(pinfo.src) .. ":" .. tostring(pinfo.src_port)
    local b = tostring(pinfo.dst) .. ":" .. tostring(pinfo.dst_port)
    if a > b then a, b = b, a end
    return a .. "|" .. b
end

-- The frame that named `id` SM-SENS, if the latest naming of `id` at or
-- before this frame did.
local function sm_sens_frame(pinfo, id)
    local best
    for _, m in ipairs(mappings[conversation(pinfo)] or {}) do
        if m.id == id and m.frame <= pinfo.number and (not best or m.frame >= best.frame) then
            best = m
        end
    end
    if best then return best.sm_sens and best.frame or nil end
    if p.prefs.assume and id == p.prefs.assume_id then return 0 end
    return nil
end

---------------------------------------------------------------------------
-- The postdissector
---------------------------------------------------------------------------

local e2ap_field = Field.new("e2ap")

local function top_item(tree, range, id, frame)
    local top = tree:add(p, range)
    top:add(f.ran_function_id, range, id):set_generated()
    if frame and frame > 0 then
        top:add(f.setup_frame, range, frame):set_generated()
    end
    return top
end

local function dissect_pdu(range, pinfo, tree)
    local ok, choice, code, ies = pcall(e2ap_ies, range)
    if not ok then return end -- not an E2AP PDU we can walk: E2AP says why
    local info = {}
    if choice == 0 and (code == PROC.E2_SETUP or code == PROC.RIC_SERVICE_UPDATE) then
        local any_named = false
        for _, ie in ipairs({ IE.RAN_FUNCTIONS_ADDED, IE.RAN_FUNCTIONS_MODIFIED }) do
            if ies[ie] then
                local ok2, fns = pcall(ran_functions, ies[ie])
                if not ok2 then
                    local t = tree:add(p, range)
                    t:add_proto_expert_info(e_e2ap, "RANfunctions-List: " ..
                        (type(fns) == "table" and (fns.what .. ": " .. fns.msg) or tostring(fns)))
                    fns = {}
                end
                for _, fn in ipairs(fns) do
                    local named = fn.oid == SM_SENS_OID
                    if not named and fn.definition then
                        local okd, short = pcall(dec_definition, fn.definition, NULL_TREE)
                        named = okd and short == SM_SENS_NAME
                    end
                    if not pinfo.visited then
                        local key = conversation(pinfo)
                        mappings[key] = mappings[key] or {}
                        table.insert(mappings[key], { frame = pinfo.number, id = fn.id, sm_sens = named })
                    end
                    if named then
                        any_named = true
                        local top = top_item(tree, range, fn.id, nil)
                        guarded(top, "RAN function definition", dec_definition, fn.definition)
                        info[#info + 1] = "RAN function " .. fn.id
                    end
                end
            end
        end
        -- Our node reports its sensing component's configuration as SM-SENS
        -- encodings (docs/sm-sens.md): shown where they decode as such.
        local cv = ies[IE.E2NODE_COMPONENT_CONFIG_ADDITION]
        if any_named and cv then
            local okc, comps = pcall(component_configs, cv)
            for _, c in ipairs(okc and comps or {}) do
                local req_ok = c.request and pcall(dec_definition, c.request, NULL_TREE)
                local resp_ok = c.response and pcall(dec_action, c.response, NULL_TREE)
                if req_ok or resp_ok then
                    local ct = tree:add(p, range):add(f.component, c.request or c.response)
                    if req_ok then guarded(ct, "component request part", dec_definition, c.request) end
                    if resp_ok then guarded(ct, "component response part", dec_action, c.response) end
                end
            end
        end
    elseif choice == 0 and (code == PROC.RIC_SUBSCRIPTION or code == PROC.RIC_INDICATION) then
        local idv = ies[IE.RAN_FUNCTION_ID]
        if not idv then return end
        local okid, id = pcall(ran_function_id, idv)
        if not okid then return end
        local frame = sm_sens_frame(pinfo, id)
        if not frame then return end
        local top = top_item(tree, range, id, frame)
        if code == PROC.RIC_SUBSCRIPTION then
            local details = ies[IE.RIC_SUBSCRIPTION_DETAILS]
            local okd, trigger, actions = pcall(subscription_details, details)
            if not okd then
                top:add_proto_expert_info(e_e2ap, "RICsubscriptionDetails: " ..
                    (type(trigger) == "table" and (trigger.what .. ": " .. trigger.msg) or tostring(trigger)))
                return
            end
            guarded(top, "event trigger", dec_trigger, trigger)
            for _, a in ipairs(actions) do
                if a.definition then guarded(top, "action definition", dec_action, a.definition) end
            end
            info[#info + 1] = "subscription"
        else
            -- Each IE value is its OCTET STRING's encoding: unwrap it.
            local h = unwrap(ies[IE.RIC_INDICATION_HEADER], "SM-SENS indication header")
            local m = unwrap(ies[IE.RIC_INDICATION_MESSAGE], "SM-SENS indication message")
            local hs = guarded(top, "indication header", dec_header, h or nil)
            local ms = guarded(top, "indication message", dec_message, m or nil, hs and h or nil)
            info[#info + 1] = (hs or "?") .. ", " .. (ms or "?")
        end
    end
    if #info > 0 then
        pinfo.cols.info:append(" [SM-SENS " .. table.concat(info, "; ") .. "]")
    end
end

function p.dissector(tvb, pinfo, tree)
    local pdus = { e2ap_field() }
    for _, fi in ipairs(pdus) do
        if fi.range then dissect_pdu(fi.range, pinfo, tree) end
    end
end

register_postdissector(p, true)
