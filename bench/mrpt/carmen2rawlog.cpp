// carmen2rawlog: CARMEN log (plain or .gz) -> MRPT rawlog in the "actions - sensory frames"
// format that `rbpf-slam` reads (one CActionCollection + CSensoryFrame pair per laser scan).
//
// Written for the hybridmap benchmark (bench/mrpt/README.md) instead of MRPT's own
// carmen2rawlog. What it does, per FLASER (and with --rear / --rear-pair, RLASER) line
//   FLASER n r1..rn x y theta odom_x odom_y odom_theta stamp host logger_stamp
// * CObservation2DRangeScan: n beams over 180 degrees starting at -pi/2; the increment is
//   pi/(n-1) for odd n (the last beam at +pi/2) and pi/n for even n (the last beam one
//   increment short of +pi/2). MRPT spreads a scan symmetrically over [-aperture/2,
//   +aperture/2], so aperture = (n-1)*increment and the scan's center offset
//   (-pi/2 + aperture/2) is folded into the sensor yaw.
// * sensorPose = robot_from_laser = inverse(odom pose) * laser pose, from the line's own
//   fields (identity for the real logs, x = +0.28 m for the simulator's front laser).
// * Ranges >= max range (no return) or <= min range are flagged invalid; maxRange is set.
// * CActionRobotMovement2D from the odometry increment since the previous emitted scan
//   (inverse(prev odom) * odom, Gaussian motion model); the first scan gets a zero increment.
// * Timestamps: the line's `stamp` (seconds) for the observation and the action.
// * --rear: RLASER scans become entries of their own; --rear-pair: each joins the sensory
//   frame of the FLASER before it, its sensor pose taken as inverse(FLASER odom) * RLASER
//   laser pose, which keeps the odometry motion between the two scans.
// A side file (--index, default OUT.rawlog.index.txt) lists, per rawlog entry (= rbpf-slam
// step): step, kind (F/R), stamp, the odometry pose and the increment, for path2tum.py.
//
// Build: bench/mrpt/build.sh. Usage: carmen2rawlog --help.

#include <mrpt/core/Clock.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace
{
struct Scan
{
	char kind = 'F';  // 'F' front (FLASER) or 'R' rear (RLASER)
	std::vector<float> ranges;
	double lx = 0, ly = 0, lth = 0;  // laser pose (odometry frame)
	double ox = 0, oy = 0, oth = 0;  // robot odometry pose
	double stamp = 0;
};

struct Options
{
	std::string in, out, index;
	bool rear = false;	 // RLASER scans as entries of their own
	bool rearPair = false;	// RLASER scans in the sensory frame of the preceding FLASER
	double maxRange = -1;  // <0: auto
	double minRange = 0.001;
	double stdError = 0.01;
	int compress = 1;  // gzip level of the rawlog (0: plain)
	long first = -1;   // <0: all scans
	// Gaussian motion model (MRPT units: a1 m/m, a2 m/deg, a3 deg/m, a4 deg/deg, minStdXY m,
	// minStdPHI deg). Defaults are MRPT's.
	double a1 = 0.01, a2 = 0.001, a3 = 1.0, a4 = 0.05, minStdXY = 0.01, minStdPHI = 0.2;
};

[[noreturn]] void usage(int code)
{
	std::fprintf(
		code ? stderr : stdout,
		"Usage: carmen2rawlog [options] IN.clf[.gz] OUT.rawlog\n"
		"Converts FLASER (and optionally RLASER) scans of a CARMEN log into an MRPT rawlog of\n"
		"CActionCollection + CSensoryFrame pairs, as rbpf-slam / icp-slam read it.\n"
		"  --index FILE         per-entry index for path2tum.py (default OUT.rawlog.index.txt)\n"
		"  --rear               also emit RLASER scans, as entries of their own\n"
		"  --rear-pair          also emit RLASER scans, each in the sensory frame of the\n"
		"                       FLASER before it (its sensor pose taken relative to that\n"
		"                       scan's odometry, so the robot's motion between them is kept)\n"
		"  --max-range M        readings >= M are 'no return' (invalid). Default: PARAM\n"
		"                       laser_front_laser_max_range, else the log's largest reading\n"
		"                       if it occurs 10+ times (a clip value), else 81.9\n"
		"  --min-range M        readings <= M are invalid (default 0.001)\n"
		"  --std-error S        range noise std. dev. stored in the scans (default 0.01 m)\n"
		"  --motion a1,a2,a3,a4,minStdXY,minStdPHI\n"
		"                       Gaussian odometry model, MRPT units (m/m, m/deg, deg/m,\n"
		"                       deg/deg, m, deg); default 0.01,0.001,1,0.05,0.01,0.2 (MRPT's)\n"
		"  --compress L         gzip level of the rawlog, 0 = plain (default 1)\n"
		"  --first N            convert only the first N rawlog entries (quick tests)\n");
	std::exit(code);
}

Options parseArgs(int argc, char** argv)
{
	Options o;
	std::vector<std::string> pos;
	for (int i = 1; i < argc; i++)
	{
		const std::string a = argv[i];
		auto val = [&]() -> std::string {
			if (i + 1 >= argc) usage(2);
			return argv[++i];
		};
		if (a == "-h" || a == "--help") usage(0);
		else if (a == "--index") o.index = val();
		else if (a == "--rear") o.rear = true;
		else if (a == "--rear-pair") o.rearPair = true;
		else if (a == "--max-range") o.maxRange = std::stod(val());
		else if (a == "--min-range") o.minRange = std::stod(val());
		else if (a == "--std-error") o.stdError = std::stod(val());
		else if (a == "--compress") o.compress = std::stoi(val());
		else if (a == "--first") o.first = std::stol(val());
		else if (a == "--motion")
		{
			std::string v = val();
			for (auto& c : v)
				if (c == ',') c = ' ';
			std::istringstream ss(v);
			if (!(ss >> o.a1 >> o.a2 >> o.a3 >> o.a4 >> o.minStdXY >> o.minStdPHI)) usage(2);
		}
		else if (!a.empty() && a[0] == '-') usage(2);
		else pos.push_back(a);
	}
	if (pos.size() != 2) usage(2);
	o.in = pos[0];
	o.out = pos[1];
	if (o.index.empty()) o.index = o.out + ".index.txt";
	return o;
}

// Reads every line of a plain or gzip-compressed file (zlib reads both transparently).
std::vector<std::string> readLines(const std::string& path)
{
	gzFile f = gzopen(path.c_str(), "rb");
	if (!f) throw std::runtime_error("cannot open " + path);
	std::vector<std::string> lines;
	std::string cur;
	char buf[1 << 16];
	while (gzgets(f, buf, sizeof(buf)))
	{
		cur += buf;
		if (!cur.empty() && cur.back() == '\n')
		{
			cur.pop_back();
			if (!cur.empty() && cur.back() == '\r') cur.pop_back();
			lines.push_back(std::move(cur));
			cur.clear();
		}
	}
	int err = 0;
	const char* msg = gzerror(f, &err);
	if (err != Z_OK && err != Z_STREAM_END)
	{
		gzclose(f);
		throw std::runtime_error("read error in " + path + ": " + msg);
	}
	gzclose(f);
	if (!cur.empty()) lines.push_back(cur);
	return lines;
}

bool parseScan(const std::string& line, Scan& s)
{
	std::istringstream ss(line);
	std::string tag;
	ss >> tag;
	if (tag == "FLASER") s.kind = 'F';
	else if (tag == "RLASER") s.kind = 'R';
	else return false;
	long n = -1;
	if (!(ss >> n) || n < 2 || n > 100000) return false;
	s.ranges.resize(n);
	for (long i = 0; i < n; i++)
	{
		double r;
		if (!(ss >> r)) return false;
		s.ranges[i] = static_cast<float>(r);
	}
	if (!(ss >> s.lx >> s.ly >> s.lth >> s.ox >> s.oy >> s.oth >> s.stamp)) return false;
	return std::isfinite(s.lx) && std::isfinite(s.ly) && std::isfinite(s.lth) &&
		std::isfinite(s.ox) && std::isfinite(s.oy) && std::isfinite(s.oth) &&
		std::isfinite(s.stamp);
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }
}  // namespace

int main(int argc, char** argv)
{
	try
	{
		const Options o = parseArgs(argc, argv);
		const auto lines = readLines(o.in);

		std::map<std::string, double> params;
		std::vector<Scan> scans;
		size_t bad = 0;
		for (const auto& l : lines)
		{
			if (l.rfind("PARAM ", 0) == 0)
			{
				std::istringstream ss(l);
				std::string tag, name, value;
				ss >> tag >> name >> value;
				char* end = nullptr;
				const double v = std::strtod(value.c_str(), &end);
				if (end && *end == '\0') params[name] = v;
				continue;
			}
			if (l.rfind("FLASER ", 0) != 0 && l.rfind("RLASER ", 0) != 0) continue;
			Scan s;
			if (!parseScan(l, s))
			{
				bad++;
				continue;
			}
			if (s.kind == 'R' && !o.rear && !o.rearPair) continue;
			scans.push_back(std::move(s));
		}
		if (o.rear && o.rearPair) throw std::runtime_error("--rear and --rear-pair exclude each other");

		// Rawlog entries: the scans of each sensory frame, the first one giving the odometry.
		std::vector<std::vector<size_t>> entries;
		for (size_t k = 0; k < scans.size(); k++)
		{
			if (o.rearPair && scans[k].kind == 'R')
			{
				if (!entries.empty()) entries.back().push_back(k);
				continue;
			}
			if (o.first >= 0 && long(entries.size()) >= o.first) break;
			entries.push_back({k});
		}
		if (entries.empty()) throw std::runtime_error("no FLASER scans in " + o.in);

		// Max range: option, PARAM, or a repeated clip value.
		double maxRange = o.maxRange;
		std::string maxRangeFrom = "--max-range";
		if (maxRange <= 0 && params.count("laser_front_laser_max_range"))
		{
			maxRange = params["laser_front_laser_max_range"];
			maxRangeFrom = "PARAM laser_front_laser_max_range";
		}
		if (maxRange <= 0)
		{
			float top = 0;
			size_t count = 0;
			for (const auto& s : scans)
				for (float r : s.ranges)
				{
					if (r > top)
					{
						top = r;
						count = 0;
					}
					if (r == top) count++;
				}
			if (count >= 10)
			{
				maxRange = top;
				maxRangeFrom = "largest reading, repeated " + std::to_string(count) + " times";
			}
			else
			{
				maxRange = 81.9;
				maxRangeFrom = "default";
			}
		}

		mrpt::obs::CActionRobotMovement2D::TMotionModelOptions mm;
		mm.modelSelection = mrpt::obs::CActionRobotMovement2D::mmGaussian;
		mm.gaussianModel.a1 = o.a1;
		mm.gaussianModel.a2 = o.a2;
		mm.gaussianModel.a3 = o.a3;
		mm.gaussianModel.a4 = o.a4;
		mm.gaussianModel.minStdXY = o.minStdXY;
		mm.gaussianModel.minStdPHI = o.minStdPHI;

		mrpt::io::CFileGZOutputStream fout;
		if (!fout.open(o.out, o.compress)) throw std::runtime_error("cannot write " + o.out);
		auto arch = mrpt::serialization::archiveFrom(fout);

		FILE* fidx = std::fopen(o.index.c_str(), "w");
		if (!fidx) throw std::runtime_error("cannot write " + o.index);
		std::fprintf(fidx,
			"# step kind stamp odom_x odom_y odom_theta inc_x inc_y inc_theta  (from %s)\n",
			o.in.c_str());

		size_t invalid = 0, total = 0, nF = 0, nR = 0;
		// One CObservation2DRangeScan, its sensor pose relative to the robot at `frameOdom`.
		auto makeScan = [&](const Scan& sc, const mrpt::poses::CPose2D& frameOdom) {
			const size_t n = sc.ranges.size();
			const double inc = (n % 2 == 1) ? M_PI / double(n - 1) : M_PI / double(n);
			const double aperture = inc * double(n - 1);
			const double center = -M_PI / 2 + aperture / 2;  // 0 for odd n
			const mrpt::poses::CPose2D laser(sc.lx, sc.ly, wrap(sc.lth));
			// inverse(odom) * laser:
			const mrpt::poses::CPose2D robotFromLaser = laser - frameOdom;

			auto obs = mrpt::obs::CObservation2DRangeScan::Create();
			obs->sensorLabel = sc.kind == 'F' ? "FLASER" : "RLASER";
			obs->timestamp = mrpt::Clock::fromDouble(sc.stamp);
			obs->aperture = static_cast<float>(aperture);
			obs->rightToLeft = true;
			obs->maxRange = static_cast<float>(maxRange);
			obs->stdError = static_cast<float>(o.stdError);
			obs->sensorPose = mrpt::poses::CPose3D(mrpt::poses::CPose2D(
				robotFromLaser.x(), robotFromLaser.y(), wrap(robotFromLaser.phi() + center)));
			obs->resizeScan(n);
			for (size_t i = 0; i < n; i++)
			{
				const float r = sc.ranges[i];
				const bool valid = std::isfinite(r) && r > o.minRange && r < maxRange;
				obs->setScanRange(i, valid ? r : static_cast<float>(maxRange));
				obs->setScanRangeValidity(i, valid);
				total++;
				if (!valid) invalid++;
			}
			(sc.kind == 'F' ? nF : nR)++;
			return obs;
		};

		mrpt::poses::CPose2D prevOdom;
		for (size_t k = 0; k < entries.size(); k++)
		{
			const Scan& s = scans[entries[k][0]];
			const mrpt::poses::CPose2D odom(s.ox, s.oy, wrap(s.oth));

			mrpt::obs::CSensoryFrame sf;
			for (size_t j : entries[k]) sf.insert(makeScan(scans[j], odom));

			const mrpt::poses::CPose2D delta =
				k == 0 ? mrpt::poses::CPose2D() : odom - prevOdom;  // inverse(prev) * odom
			prevOdom = odom;

			mrpt::obs::CActionRobotMovement2D act;
			act.computeFromOdometry(delta, mm);
			act.timestamp = mrpt::Clock::fromDouble(s.stamp);
			mrpt::obs::CActionCollection acts;
			acts.insert(act);

			arch << acts << sf;

			std::fprintf(fidx, "%zu %c %.6f %.9f %.9f %.9f %.17g %.17g %.17g\n", k, s.kind,
				s.stamp, odom.x(), odom.y(), odom.phi(), delta.x(), delta.y(), delta.phi());
		}
		std::fclose(fidx);

		std::fprintf(stderr,
			"carmen2rawlog: %s -> %s: %zu entries (%zu FLASER, %zu RLASER scans), %zu unparsable "
			"lines skipped; max range %.3f m (%s); %.2f%% of readings invalid\n",
			o.in.c_str(), o.out.c_str(), entries.size(), nF, nR, bad, maxRange,
			maxRangeFrom.c_str(), total ? 100.0 * double(invalid) / double(total) : 0.0);
		return 0;
	}
	catch (const std::exception& e)
	{
		std::fprintf(stderr, "carmen2rawlog: error: %s\n", e.what());
		return 1;
	}
}
